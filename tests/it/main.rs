//! The integration tests, one module per class of case, gathered in one test binary so that
//! the library and HiGHS are linked once rather than once per file. Shared helpers (the
//! small scenarios, running the binary, scratch folders) live in [`common`].

mod common;

mod bad_corpus;
mod bad_input;
mod caps;
mod certify;
mod docs_links;
mod export;
mod feasible;
mod infeasible;
mod layers;
mod limits;
mod observe;
mod outputs;
mod paper;
mod parallel;
mod plots;
mod polygons;
mod properties;
mod radar_models;
mod receding;
mod reports;
mod scales;
mod terrain;
mod terrain_bounds;
mod tradeoff;
mod warm_start;
