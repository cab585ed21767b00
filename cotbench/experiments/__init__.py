"""Experiments: the thesis' scenarios and protocol, learners, the benchmark, the full
reproduction and its report."""
