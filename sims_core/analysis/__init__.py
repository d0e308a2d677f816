"""Measuring the processing against reference annotations: evaluation and sweeps (§4.8, §7.4-7.6)."""
