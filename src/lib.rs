//! Shared fixtures for the workspace-level tests and benchmarks: sample chains and seeded states.
