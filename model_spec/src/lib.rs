//! The `.eom` modelling language for linear mechanical systems.
//!
//! Pipeline: text → tokens ([`lex`]) → syntax tree ([`parse`]) → checked model
//! ([`elab`]) → exact symbolic equations of motion ([`derive`]), plus an
//! element-by-element numeric evaluator of T, V, D ([`energy`]) as an
//! independent path for tests.

pub mod ast;
pub mod diag;
pub mod lex;
pub mod parse;
pub mod poly;
pub mod rational;
pub mod units;
