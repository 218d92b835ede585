//! Files in and out: JSON Lines cases for `musclewrap eval`.

pub mod jsonl;
pub mod npy;
pub mod plot;
