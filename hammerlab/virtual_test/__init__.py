"""The virtual impact test: a test config in, a `TestResult` out (see `chain.run_test`)."""
