"""The last stage of the journey: results to files (CSV, PNG, HDF5, UFF) and review.

The run's writers (CSV, PNG, HDF5) take the result the chain computed
(`hammerlab.virtual_test.result.TestResult`); the review of a file (`report`, the index
page, the UFF export) takes what `hdf5.read_result` gives back from it (`hdf5.StoredResult`).
Nothing here computes physics.
"""
