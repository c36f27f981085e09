//! `illum lab`: the command line of the lighting lab, which lives in the `illum-lab` crate.

use crate::Failure;
use illum_lab::{LabError, LabOptions, DEFAULT_PORT};
use std::net::IpAddr;
use std::path::PathBuf;

/// `illum lab`'s arguments.
#[derive(clap::Args)]
pub(crate) struct LabArgs {
    /// A scene file (TOML) or an OBJ model to open first. Without one: the lecture's Phong
    /// figure.
    scene: Option<PathBuf>,
    /// The port to listen on; 0 picks a free one (the URL printed says which).
    #[arg(long, default_value_t = DEFAULT_PORT, value_name = "PORT")]
    port: u16,
    /// The address to listen on (default 127.0.0.1, this machine only). An address other
    /// machines can reach needs --listen-any as well.
    #[arg(long, value_name = "IP")]
    address: Option<IpAddr>,
    /// Allow other machines to connect: listen on 0.0.0.0, or on a non-loopback --address.
    /// Anyone who can reach the port can then use the lab.
    #[arg(long)]
    listen_any: bool,
    /// The folder of example scenes the picker lists (its *.toml files).
    #[arg(long, default_value = "scenes", value_name = "DIR")]
    scenes: PathBuf,
}

/// Run `illum lab` until Ctrl-C.
pub(crate) fn lab_command(args: &LabArgs, quiet: bool) -> Result<(), Failure> {
    let options = LabOptions {
        scene: args.scene.clone(),
        port: args.port,
        address: args.address,
        listen_any: args.listen_any,
        scenes: args.scenes.clone(),
        quiet,
    };
    illum_lab::serve(&options).map_err(|e| match e {
        LabError::BadInput(_) => Failure::bad_input(e.report()),
        LabError::Failed(_) => Failure::failed(e.report()),
    })
}
