//! `arm sim --pty`: the simulated ZJU-I on a pseudo-terminal, until Ctrl-C.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Args;

use super::Failure;
use super::check::start_or_zero;
use crate::clock::Clock;
use crate::exec::fault_words;
use crate::lang::mission::Scene;
use crate::link::port::Pty;
use crate::robot::Robot;
use crate::sim::{Config, Device, Event, serve};

/// Arguments of `arm sim`.
#[derive(Debug, Args)]
pub(crate) struct SimArgs {
    /// Serve on a new pseudo-terminal and print its path (the one way to reach it for now, so
    /// it may be left out).
    #[arg(long)]
    pty: bool,
    /// The scene (table, obstacles, blocks) from this script, or nothing but the arm.
    #[arg(long, value_name = "FILE.arm")]
    scene: Option<PathBuf>,
    /// The joint state it starts in (default: the zero position), in degrees,
    /// e.g. "j(0, 30, 60, 0, -30, 0)".
    #[arg(long, value_name = "JOINTS", allow_hyphen_values = true)]
    from: Option<String>,
}

pub(crate) fn run(args: &SimArgs) -> Result<(), Failure> {
    let _ = args.pty;
    let robot = Robot::zju1();
    let start = start_or_zero(args.from.as_deref(), &robot)?;
    let scene = match &args.scene {
        Some(path) => load_scene(path, &robot)?,
        None => Scene::default(),
    };
    let pty = Pty::open().map_err(|e| {
        eprintln!("error: cannot open a pseudo-terminal: {e}");
        Failure::Link
    })?;
    let Pty {
        mut device_end,
        path,
        held,
    } = pty;
    println!("simulated ZJU-I on {path}");
    if let Some(file) = &args.scene {
        println!("scene: {}: {}", file.display(), scene_words(&scene));
    }
    println!("connect with: arm run SCRIPT.arm --port {path}   (Ctrl-C stops the simulator)");
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let mut device = Device::new(&robot, &scene, start, Config::default());
    let clock = Clock::wall();
    let events = clock.clone();
    let mut say =
        |e: &Event| eprintln!("{:>9.3} s  {}", events.now().as_secs_f64(), event_words(e));
    let served = serve(&mut device, &mut device_end, &clock, &stop, &mut say);
    drop(held);
    served.map_err(|e| {
        eprintln!("error: {path}: {e}");
        Failure::Link
    })
}

/// The scene of a script, which must elaborate without errors (also `arm reach --scene`).
pub(super) fn load_scene(path: &std::path::Path, robot: &Robot) -> Result<Scene, Failure> {
    let loaded = crate::lang::load(path, &super::FsLoader, robot)
        .map_err(|e| super::unreadable(path, &e))?;
    if loaded.diagnostics.has_errors() {
        let list: Vec<&crate::diagnostic::Diagnostic> = loaded.diagnostics.sorted();
        let text = crate::diagnostic::render::render(
            &list,
            &loaded.sources,
            super::output::stdout_style(),
            100,
        );
        eprint!("{text}");
        eprintln!(
            "error: --scene {}: the script has errors (see above), so its scene is not sure; fix \
             them, or put the scene statements in a file of their own",
            path.display()
        );
        return Err(Failure::Usage);
    }
    Ok(loaded.mission.scene)
}

/// `table, 1 obstacle, 2 blocks`.
fn scene_words(scene: &Scene) -> String {
    let mut parts = Vec::new();
    if scene.table.is_some() {
        parts.push("table".to_string());
    }
    parts.push(super::output::plural(scene.obstacles.len(), "obstacle"));
    parts.push(super::output::plural(scene.blocks.len(), "block"));
    parts.join(", ")
}

fn event_words(e: &Event) -> String {
    match e {
        Event::Connected => "a host connected".to_string(),
        Event::Streaming { period } => format!("streaming every {} ms", period.as_millis()),
        Event::Finished { setpoints } => format!("done: {setpoints} setpoints"),
        Event::Stopped => "stopped by the host".to_string(),
        Event::Halted { kind, detail, .. } => {
            format!("halted: {}: {detail}", fault_words(*kind))
        }
    }
}
