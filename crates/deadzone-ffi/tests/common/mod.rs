pub mod counts;
pub mod sequence;
