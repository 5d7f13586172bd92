//! Dynamic-programming global planner maximising the sum of spectral efficiency (the paper's Algorithm 1)
