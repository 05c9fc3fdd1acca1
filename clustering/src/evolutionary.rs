//! placeholder
#![allow(missing_docs)]
pub struct EvolutionReport;
pub struct EvolutionaryParams;
pub struct EvolutionaryPartitioner;
