"""Features: the causal half-Gaussian filter, R and P, input windows, splits and normalization."""
