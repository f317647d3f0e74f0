//! Command-line subcommands: each file parses its arguments and calls the library.
pub mod bench;
pub mod calibrate;
pub mod comfort;
pub mod field;
pub mod modal;
pub mod run;
pub mod simulate;
pub mod slurm;
pub mod summary;
pub mod sweep;
pub mod traffic;
pub mod validate;
pub mod vehicle;
