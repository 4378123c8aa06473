//! One file per subcommand.

pub mod files;
pub mod list;
pub mod model;
pub mod ocm;
pub mod records;
pub mod reproduce;
pub mod run;
pub mod table;
pub mod verbs;
