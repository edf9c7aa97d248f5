"""Comparison with the paper's modal table (configs/modal_table.yaml)."""
