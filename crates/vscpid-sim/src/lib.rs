//! Sampled-data simulator for vscpid.
