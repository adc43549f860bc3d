//! The stiffness benchmark suite behind `stiff bench`: one registry of cases ([`case`]),
//! references ([`mod@reference`]), largest stable step ([`stability`]), work-precision
//! ([`work_precision`]), tolerance sweeps of the error-controlled schemes
//! ([`tolerance_sweep`]), energy decay ([`energy_decay`]), cost growth ([`cost_growth`]), the
//! report ([`report`], [`table`], [`csv`]); the SVG plots are drawn by the `stiff` command line.
//!
//! Every number is reported with its definition: errors are position errors at T in metres
//! ([`error_metric`]), stability is defined in [`stability`].

pub mod cache_key;
pub mod case;
pub mod case_scene;
pub mod checks;
pub mod cost_growth;
pub mod csv;
pub mod energy_decay;
mod error;
pub mod error_metric;
pub mod output;
pub mod reference;
pub mod report;
pub mod runner;
pub mod stability;
pub mod stream;
pub mod table;
pub mod tolerance_sweep;
pub mod work_precision;

pub use case::{all_cases, find_case, suite_cases, BenchCase, ReferenceKind, Suite, SweepFamily};
pub use error::BenchError;
pub use report::SuiteReport;
pub use runner::{run_suite, CaseTag, NoProgress, Progress, SuiteOptions};
pub use stability::{largest_stable_step, StabilityOptions, StabilityResult, StableStep};
