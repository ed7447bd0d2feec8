//! A "porkchop" map of the polar low-thrust transfer: the minimal cost J of going from the
//! circular orbit r = 1 to r = r_T in time T (μ = 1, the final angle free), over a grid of
//! target radii × transfer times, every cell a full solve (Gauss2, order 4, N = 32), each row
//! warm-started along T. The cells are solved by `ocp::Batch`, once on one thread and once on
//! all of them, to measure the speed-up.
//!
//! ```text
//! cargo run --release --example porkchop -- [--size RxC] [--threads K] [--json] [--out DIR]
//!     [--shard I/N | --merge]
//! ```
//!
//! Writes `porkchop.svg` (heat map of log J with contours, the Hohmann time dashed, failed
//! cells hatched) and `porkchop.csv` to `DIR` (default `target/porkchop`). With `--shard I/N`
//! it solves only the rows I, I + N, … and writes `shard-I-of-N.jsonl` (one line per cell);
//! `--merge` reads the shard files of `DIR`, checks that they cover the grid, and draws the
//! map exactly as the one-process run does.

#[path = "support/heatmap.rs"]
mod heatmap;
#[path = "support/sweep.rs"]
mod sweep;

use std::path::{Path, PathBuf};
use std::time::Instant;

use ocp::Batch;
use sweep::{Cell, Grid, Shard};

struct Args {
    rows: usize,
    cols: usize,
    threads: usize,
    shard: Option<Shard>,
    merge: bool,
    json: bool,
    out: PathBuf,
}

const USAGE: &str =
    "usage: porkchop [--size RxC] [--threads K] [--json] [--out DIR] [--shard I/N | --merge]";

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        rows: 50,
        cols: 50,
        threads: 0,
        shard: None,
        merge: false,
        json: false,
        out: "target/porkchop".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match a.as_str() {
            "--size" => (args.rows, args.cols) = parse_size(&value("--size")?)?,
            "--threads" => {
                args.threads = value("--threads")?
                    .parse()
                    .map_err(|e| format!("--threads: {e}"))?
            }
            "--shard" => args.shard = Some(Shard::parse(&value("--shard")?)?),
            "--merge" => args.merge = true,
            "--json" => args.json = true,
            "--out" => args.out = value("--out")?.into(),
            "--help" | "-h" => return Err(USAGE.into()),
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    if args.merge && args.shard.is_some() {
        return Err("--shard and --merge exclude each other".into());
    }
    Ok(args)
}

/// `RxC`: rows (target radii) × columns (transfer times), each at least 2.
fn parse_size(text: &str) -> Result<(usize, usize), String> {
    let (r, c) = text
        .split_once(['x', 'X'])
        .ok_or(format!("--size {text}: expected RxC"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|e| format!("--size {text}: {e}"))
    };
    let (rows, cols) = (parse(r)?, parse(c)?);
    if rows < 2 || cols < 2 {
        return Err(format!("--size {text}: needs at least 2x2"));
    }
    Ok((rows, cols))
}

fn main() {
    let args = parse_args().unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2);
    });
    let grid = Grid::porkchop(args.rows, args.cols);
    println!(
        "porkchop: {} r_T in [{}, {}] × {} T in [{}, {}], {} N = {} per cell",
        grid.rows(),
        grid.radii.lo,
        grid.radii.hi,
        grid.cols(),
        grid.times.lo,
        grid.times.hi,
        grid.scheme.name(),
        grid.steps
    );
    let result = match (args.shard, args.merge) {
        (Some(shard), _) => run_shard(&args, &grid, shard),
        (None, true) => run_merge(&args, &grid),
        (None, false) => run_all(&args, &grid),
    };
    if let Err(e) = result {
        eprintln!("{e}");
        std::process::exit(1);
    }
}

/// The whole map in this process: on one thread, then on all (`--threads`), checked to agree.
fn run_all(args: &Args, grid: &Grid) -> Result<(), String> {
    let rows: Vec<usize> = (0..grid.rows()).collect();
    let workers = Batch::new(args.threads)
        .chains(grid.cols())
        .workers(grid.rows() * grid.cols());
    let start = Instant::now();
    let cells = sweep::solve_rows(grid, &rows, 1);
    let serial = start.elapsed().as_secs_f64();
    let (parallel, identical) = if workers > 1 {
        let start = Instant::now();
        let again = sweep::solve_rows(grid, &rows, args.threads);
        (start.elapsed().as_secs_f64(), again == cells)
    } else {
        (serial, true)
    };
    let converged = converged(&cells);
    println!("  converged cells: {converged} of {}", cells.len());
    println!("  1 thread: {serial:.3} s");
    if workers > 1 {
        println!(
            "  {workers} threads: {parallel:.3} s (speed-up {:.2}×), results identical: {identical}",
            serial / parallel
        );
    }
    write_map(grid, &cells, &args.out)?;
    if args.json {
        println!(
            "{{\"rows\":{},\"cols\":{},\"cells\":{},\"converged\":{converged},\"scheme\":\"{}\",\"steps\":{},\"threads\":{workers},\"seconds_1_thread\":{serial},\"seconds_threads\":{parallel},\"speedup\":{},\"identical\":{identical}}}",
            grid.rows(),
            grid.cols(),
            cells.len(),
            grid.scheme.name(),
            grid.steps,
            serial / parallel
        );
    }
    if identical {
        Ok(())
    } else {
        Err("the runs on one and on several threads differ".into())
    }
}

/// Shard `shard`: its rows, into `shard-i-of-n.jsonl`.
fn run_shard(args: &Args, grid: &Grid, shard: Shard) -> Result<(), String> {
    let start = Instant::now();
    let (path, cells) = sweep::write_shard(grid, shard, args.threads, &args.out)?;
    let seconds = start.elapsed().as_secs_f64();
    let converged = converged(&cells);
    println!(
        "  shard {}/{}: {} rows, {converged} of {} cells converged in {seconds:.3} s; wrote {}",
        shard.index,
        shard.count,
        shard.rows(grid).len(),
        cells.len(),
        path.display()
    );
    if args.json {
        println!(
            "{{\"shard\":{},\"of\":{},\"cells\":{},\"converged\":{converged},\"seconds\":{seconds},\"file\":\"{}\"}}",
            shard.index,
            shard.count,
            cells.len(),
            path.display()
        );
    }
    Ok(())
}

/// All shard files of `--out`, checked and drawn.
fn run_merge(args: &Args, grid: &Grid) -> Result<(), String> {
    let cells = sweep::merge(grid, &args.out)?;
    let converged = converged(&cells);
    println!("  merged {} cells, {converged} converged", cells.len());
    write_map(grid, &cells, &args.out)?;
    if args.json {
        println!(
            "{{\"rows\":{},\"cols\":{},\"cells\":{},\"converged\":{converged},\"merged\":true}}",
            grid.rows(),
            grid.cols(),
            cells.len()
        );
    }
    Ok(())
}

fn converged(cells: &[Cell]) -> usize {
    cells.iter().filter(|c| c.cost.is_some()).count()
}

/// `porkchop.csv` and `porkchop.svg` in `dir`.
fn write_map(grid: &Grid, cells: &[Cell], dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let (csv, svg) = (dir.join("porkchop.csv"), dir.join("porkchop.svg"));
    let write = |path: &Path, text: String| {
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    };
    write(&csv, sweep::csv(cells))?;
    write(&svg, picture(grid, cells))?;
    println!("  wrote {} and {}", csv.display(), svg.display());
    Ok(())
}

/// The heat map of log₁₀ J: contours at 1, 2, 5 × 10^k, the Hohmann time dashed.
fn picture(grid: &Grid, cells: &[Cell]) -> String {
    let values: Vec<Option<f64>> = cells
        .iter()
        .map(|c| c.cost.filter(|&j| j > 0.0).map(f64::log10))
        .collect();
    let levels = (-5..=1)
        .flat_map(|k| [1.0, 2.0, 5.0].map(|m: f64| (m * 10f64.powi(k)).log10()))
        .collect();
    let ticks = (-5..=1).map(|k| (f64::from(k), format!("1e{k}"))).collect();
    let hohmann = (0..=100)
        .map(|i| {
            let r = grid.radii.value(0) + (grid.radii.hi - grid.radii.lo) * f64::from(i) / 100.0;
            (Grid::hohmann_time(r), r)
        })
        .collect();
    let map = heatmap::HeatMap {
        title: "low-thrust transfer r = 1 → r_T in time T: cost J = ∫ ½ u² dt".into(),
        x_label: "transfer time T".into(),
        y_label: "target radius r_T".into(),
        colour_label: "J (log scale; contours at 1, 2, 5 × 10^k)".into(),
        x_range: (grid.times.lo, grid.times.hi),
        y_range: (grid.radii.lo, grid.radii.hi),
        rows: grid.rows(),
        cols: grid.cols(),
        values: &values,
        levels,
        ticks,
        overlay: Some(("Hohmann time".into(), hohmann)),
    };
    heatmap::render(&map, 10.0)
}
