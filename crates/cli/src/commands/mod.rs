//! One module per subcommand: `Args` (clap) and `run`.

pub mod atlas;
pub mod body;
pub mod ensemble;
pub mod floquet;
pub mod ic;
pub mod integrate;
pub mod lyapunov;
pub mod orbit;
pub mod orbits;
pub mod poincare;
pub mod pure;
pub mod shards;
pub mod slurm;
pub mod sweep;
pub mod trajectory;
pub mod zones;
