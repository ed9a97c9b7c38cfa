"""One printer per target: C99, numpy, CasADi."""
