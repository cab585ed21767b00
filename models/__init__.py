"""Learners for Cost of Transport regression, all with scikit-learn's interface."""
