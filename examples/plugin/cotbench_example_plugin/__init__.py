"""An example cotbench plug-in package: one learner and one feature the thesis does not have."""

__version__ = "0.1.0"
