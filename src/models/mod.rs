//! Hybrid models A and B of the paper (section III) on the general integrator: being written.
