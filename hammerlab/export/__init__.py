"""The last stage of the journey: results to files (CSV, PNG, HDF5, UFF) and review.

Every writer takes a result object (`hammerlab.virtual_test.result.TestResult`); nothing
here computes physics.
"""
