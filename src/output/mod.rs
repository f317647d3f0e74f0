//! Output tables (Parquet) and reports: the one Parquet writer ([`table`]), the schemas of every
//! table wvb writes ([`samples`], [`event`], [`modes`]) and the plots ([`report`]).
pub mod accident;
pub mod event;
pub mod modes;
pub mod rail;
pub mod report;
pub mod samples;
pub mod table;
