//! General hybrid-system integrator in the spirit of the HyEQ toolbox: being written.
