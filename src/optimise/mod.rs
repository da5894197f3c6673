//! Kriging (Gaussian process), EGO ask/tell, cost J, weights, studies, sensitivity.
