//! What comes out: files written whole or not at all ([`files`], [`npy`]), the sweep's arrays
//! and tables ([`arrays`], [`csv`]), its summary ([`summary`]), the cross-check of sampled
//! results against the f64 reference ([`check`]), plots ([`plot`], [`heatmap`], which a run draws: [`plots`]), what a shard's summary says
//! of it ([`shard`]), the JSON Lines of
//! `musclewrap eval` ([`jsonl`]) and of `musclewrap inspect` ([`inspect`]).

pub mod arrays;
pub mod check;
pub mod csv;
pub mod files;
pub mod heatmap;
pub mod inspect;
pub mod jsonl;
pub mod npy;
pub mod plot;
pub mod plots;
pub mod shard;
pub mod summary;
