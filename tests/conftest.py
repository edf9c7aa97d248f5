"""The test session runs BLAS on one thread, in this process and in every process it
starts, as the console script does (`hammerlab.entry.single_thread_env`, before numpy
loads): results compared bit for bit between a run in this process and one in a worker
process (campaigns: serial, local pool, Dask) then come from the same arithmetic."""

from hammerlab.entry import single_thread_env

single_thread_env()
