//! Theorem 1 of the paper as a tool (see the crate README / docs/controllers.md).
