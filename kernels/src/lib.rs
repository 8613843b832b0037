//! Generated equation kernels and the numeric analysis on top of them.
#![no_std]
