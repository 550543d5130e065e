//! What several commands share, so that no command calls into another: the initial
//! condition of one trajectory ([`ic`]), sections of phase space ([`section`]), the orbit
//! commands' guesses, errors and tables ([`orbits`]), sharded runs ([`shards`]), the
//! outputs of an atlas and of an ensemble that their run and `kirchhoff merge` both write
//! ([`atlas_outputs`], [`ensemble_outputs`]) and checks of a spec ([`spec`]).

pub mod atlas_outputs;
pub mod ensemble_outputs;
pub mod ic;
pub mod orbits;
pub mod section;
pub mod shards;
pub mod spec;
