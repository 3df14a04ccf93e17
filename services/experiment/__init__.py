"""The experiment: the data-collection routine over any number of simulator workers."""
