"""Analysis of closed-loop runs: metrics, the comparison job and its figures."""
