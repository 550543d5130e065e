//! One module per subcommand: `Args` (clap) and `run`.

pub mod body;
pub mod floquet;
pub mod integrate;
pub mod pure;
pub mod sweep;
pub mod zones;
