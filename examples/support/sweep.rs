//! The sweep of the porkchop example: the polar low-thrust transfer from r = 1 to r = r_T in
//! time T on a grid of cells (r_T × T), solved row by row with warm starts along T; the split
//! of the rows into shards, and the JSON-lines files that shards are written to and merged
//! from. (Also included by `tests/batch.rs`.)
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use ocp::models::OrbitPolar;
use ocp::{Batch, Final, NewtonOptions, Problem, Scheme, Solution, SolveError};

/// `n` equally spaced values from `lo` to `hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub n: usize,
}

impl Axis {
    /// Value `i`: `lo + (hi − lo) i/(n − 1)` (`lo` when `n = 1`).
    pub fn value(&self, i: usize) -> f64 {
        if self.n < 2 {
            return self.lo;
        }
        self.lo + (self.hi - self.lo) * i as f64 / (self.n - 1) as f64
    }
}

/// The grid: one row per target radius, one column per transfer time; every cell a full
/// solve with `steps` steps of `scheme`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub radii: Axis,
    pub times: Axis,
    pub steps: usize,
    pub scheme: Scheme,
}

impl Grid {
    /// `rows × cols` cells over r_T ∈ [1.2, 3] and T ∈ [2.5, 12.5] (the Hohmann times
    /// π((1 + r_T)/2)^{3/2} run from 3.6 to 8.9).
    pub fn porkchop(rows: usize, cols: usize) -> Self {
        Self {
            radii: Axis {
                lo: 1.2,
                hi: 3.0,
                n: rows,
            },
            times: Axis {
                lo: 2.5,
                hi: 12.5,
                n: cols,
            },
            steps: 32,
            scheme: Scheme::Gauss2,
        }
    }

    pub fn rows(&self) -> usize {
        self.radii.n
    }

    pub fn cols(&self) -> usize {
        self.times.n
    }

    /// The transfer of cell `(row, col)`: the polar problem of `OrbitTransfer` (from the
    /// circular orbit r = 1 to the one of radius r_T, the final angle free) with the horizon
    /// T given directly rather than in periods of the transfer ellipse.
    pub fn problem<'a>(
        &self,
        model: &'a OrbitPolar,
        (row, col): (usize, usize),
    ) -> Problem<'a, OrbitPolar, 2, 1> {
        let rt = self.radii.value(row);
        Problem::new(model, self.times.value(col), self.steps)
            .scheme(self.scheme)
            .initial([1.0, 0.0], [0.0, 1.0])
            .final_conditions(Final::fixed([rt, 0.0], [0.0, rt.powf(-1.5)]).free_q(1))
    }

    /// The Hohmann transfer time `π ((1 + r_T)/2)^{3/2}` to radius `r_target`.
    pub fn hohmann_time(r_target: f64) -> f64 {
        std::f64::consts::PI * ((1.0 + r_target) / 2.0).powf(1.5)
    }
}

/// The outcome of one cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    pub row: usize,
    pub col: usize,
    pub r_target: f64,
    pub horizon: f64,
    /// The cost J, or `None` when the solve failed.
    pub cost: Option<f64>,
    /// Newton iterations of the solve that converged (0 for a failed cell).
    pub iterations: usize,
    /// `converged`, or the error of the failed solve.
    pub status: String,
}

impl Cell {
    fn new(
        grid: &Grid,
        (row, col): (usize, usize),
        result: &Result<Solution<2, 1>, SolveError>,
    ) -> Self {
        let (cost, iterations, status) = match result {
            Ok(sol) => (Some(sol.cost()), sol.iterations(), "converged".to_string()),
            Err(e) => (None, 0, e.to_string()),
        };
        Self {
            row,
            col,
            r_target: grid.radii.value(row),
            horizon: grid.times.value(col),
            cost,
            iterations,
            status,
        }
    }
}

/// The cells as CSV, one line per cell (an empty cost for a failed one).
pub fn csv(cells: &[Cell]) -> String {
    let mut out = String::from("row,col,r_target,horizon,cost,iterations,status\n");
    for c in cells {
        let cost = c.cost.map_or(String::new(), |v| v.to_string());
        let status = c.status.replace('"', "'");
        let _ = writeln!(
            out,
            "{},{},{},{},{cost},{},\"{status}\"",
            c.row, c.col, c.r_target, c.horizon, c.iterations
        );
    }
    out
}

/// Newton settings of the sweep: a cell that has not converged in 40 iterations is failed.
pub fn options() -> NewtonOptions {
    NewtonOptions {
        max_iterations: 40,
        ..NewtonOptions::default()
    }
}

/// Solves the given rows of `grid` on `threads` threads (0: all), each row one warm-start
/// chain along T; the cells come back row by row in the order of `rows`.
pub fn solve_rows(grid: &Grid, rows: &[usize], threads: usize) -> Vec<Cell> {
    let model = OrbitPolar { mu: 1.0 };
    let jobs: Vec<(usize, usize)> = (rows.iter())
        .flat_map(|&row| (0..grid.cols()).map(move |col| (row, col)))
        .collect();
    // Without the fallbacks of `solve()`: they recover about 1 % more cells (the shortest
    // transfers to the outer radii) at four times the cost of the whole map.
    let results = Batch::new(threads)
        .chains(grid.cols())
        .solve(&jobs, |&&cell| {
            let problem = grid.problem(&model, cell);
            problem.solver().options(options()).fallbacks(false)
        });
    jobs.iter()
        .zip(&results)
        .map(|(&cell, result)| Cell::new(grid, cell, result))
        .collect()
}

/// Shard `index` of `count`: it solves rows `index, index + count, …` (interleaved, so that
/// the hard rows at large r_T are spread over the shards).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parses `i/n` with `i < n`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("--shard {text}: expected i/n"))?;
        let index = i
            .trim()
            .parse()
            .map_err(|e| format!("--shard {text}: {e}"))?;
        let count = n
            .trim()
            .parse()
            .map_err(|e| format!("--shard {text}: {e}"))?;
        if index >= count {
            return Err(format!("--shard {text}: needs 0 ≤ i < n"));
        }
        Ok(Self { index, count })
    }

    /// The rows of `grid` this shard solves.
    pub fn rows(&self, grid: &Grid) -> Vec<usize> {
        (self.index..grid.rows()).step_by(self.count).collect()
    }

    /// `shard-i-of-n.jsonl` in `dir`.
    pub fn path(&self, dir: &Path) -> PathBuf {
        dir.join(format!("shard-{}-of-{}.jsonl", self.index, self.count))
    }
}

/// The header line of a shard file: the grid it belongs to.
fn header(grid: &Grid, shard: Shard) -> String {
    format!(
        "{{\"shard\":{},\"of\":{},\"rows\":{},\"cols\":{},\"r_target\":[{},{}],\"horizon\":[{},{}],\"steps\":{},\"scheme\":\"{}\"}}",
        shard.index,
        shard.count,
        grid.rows(),
        grid.cols(),
        grid.radii.lo,
        grid.radii.hi,
        grid.times.lo,
        grid.times.hi,
        grid.steps,
        grid.scheme.name()
    )
}

/// One cell as a JSON object on one line (numbers in Rust's shortest round-trip form, so that
/// reading them back gives the same bits).
pub fn cell_line(cell: &Cell) -> String {
    let cost = cell.cost.map_or("null".to_string(), |c| c.to_string());
    format!(
        "{{\"row\":{},\"col\":{},\"r_target\":{},\"horizon\":{},\"cost\":{cost},\"iterations\":{},\"status\":\"{}\"}}",
        cell.row,
        cell.col,
        cell.r_target,
        cell.horizon,
        cell.iterations,
        escape(&cell.status)
    )
}

fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out
}

/// The shard file's text: its header and one line per cell.
pub fn shard_text(grid: &Grid, shard: Shard, cells: &[Cell]) -> String {
    let mut text = header(grid, shard);
    text.push('\n');
    for cell in cells {
        text.push_str(&cell_line(cell));
        text.push('\n');
    }
    text
}

/// Solves shard `shard` of `grid` and writes its file into `dir`; returns its path and cells.
pub fn write_shard(
    grid: &Grid,
    shard: Shard,
    threads: usize,
    dir: &Path,
) -> Result<(PathBuf, Vec<Cell>), String> {
    let cells = solve_rows(grid, &shard.rows(grid), threads);
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let path = shard.path(dir);
    std::fs::write(&path, shard_text(grid, shard, &cells))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok((path, cells))
}

/// Reads every `shard-i-of-n.jsonl` in `dir` and assembles the full grid, row-major. Fails
/// unless there is one set of shards `0 … n − 1`, each made for `grid`, that together hold
/// every cell exactly once.
pub fn merge(grid: &Grid, dir: &Path) -> Result<Vec<Cell>, String> {
    let count = shard_count(dir)?;
    let mut cells: Vec<Option<Cell>> = vec![None; grid.rows() * grid.cols()];
    for index in 0..count {
        let shard = Shard { index, count };
        let path = shard.path(dir);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            format!(
                "shard {index} of {count} is missing ({}: {e})",
                path.display()
            )
        })?;
        let mut lines = text.lines();
        let expected = header(grid, shard);
        match lines.next() {
            Some(line) if line == expected => {}
            line => {
                return Err(format!(
                    "{} (shard {index} of {count}) was not made for this grid: its header is\n  {}\nwhere this grid's is\n  {expected}",
                    path.display(),
                    line.unwrap_or("(none)")
                ));
            }
        }
        for (n, line) in lines.enumerate() {
            let at = |e: String| format!("{}:{}: {e}", path.display(), n + 2);
            let cell = parse_cell(line).map_err(at)?;
            place(grid, &mut cells, cell).map_err(at)?;
        }
    }
    let missing = cells.iter().filter(|c| c.is_none()).count();
    if missing > 0 {
        return Err(format!("{missing} cells are missing from the shards"));
    }
    Ok(cells.into_iter().flatten().collect())
}

/// The shard count `n` of the files `shard-i-of-n.jsonl` in `dir` (one `n` only).
fn shard_count(dir: &Path) -> Result<usize, String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
    let mut counts = std::collections::BTreeSet::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = name
            .strip_prefix("shard-")
            .and_then(|n| n.strip_suffix(".jsonl"))
        else {
            continue;
        };
        if let Some((_, n)) = rest.split_once("-of-") {
            counts.insert(n.parse::<usize>().map_err(|e| format!("{name}: {e}"))?);
        }
    }
    match counts.len() {
        0 => Err(format!("no shard files in {}", dir.display())),
        1 => Ok(counts.into_iter().sum()),
        _ => Err(format!(
            "shard files of different counts in {}: {counts:?}",
            dir.display()
        )),
    }
}

/// Puts `cell` in its slot, checking that it belongs to the grid and is not there yet.
fn place(grid: &Grid, cells: &mut [Option<Cell>], cell: Cell) -> Result<(), String> {
    if cell.row >= grid.rows() || cell.col >= grid.cols() {
        return Err(format!(
            "cell ({}, {}) is outside the grid",
            cell.row, cell.col
        ));
    }
    // Every field that the grid fixes: a cell of another sweep is not merged.
    let (r_target, horizon) = (grid.radii.value(cell.row), grid.times.value(cell.col));
    if cell.r_target != r_target {
        return Err(format!(
            "cell ({}, {}) has r_T = {} where this grid has {r_target}",
            cell.row, cell.col, cell.r_target
        ));
    }
    if cell.horizon != horizon {
        return Err(format!(
            "cell ({}, {}) has the horizon {} where this grid has {horizon}",
            cell.row, cell.col, cell.horizon
        ));
    }
    let slot = &mut cells[cell.row * grid.cols() + cell.col];
    if slot.is_some() {
        return Err(format!("cell ({}, {}) appears twice", cell.row, cell.col));
    }
    *slot = Some(cell);
    Ok(())
}

/// Parses a line written by [`cell_line`].
pub fn parse_cell(line: &str) -> Result<Cell, String> {
    let fields = parse_object(line)?;
    let get = |key: &str| fields.get(key).ok_or(format!("no field `{key}`"));
    let number = |key: &str| match get(key)? {
        Value::Number(x) => Ok(*x),
        _ => Err(format!("field `{key}` is not a number")),
    };
    let index = |key: &str| {
        let x = number(key)?;
        if x >= 0.0 && x.fract() == 0.0 {
            Ok(x as usize)
        } else {
            Err(format!("field `{key}` is not an index"))
        }
    };
    let cost = match get("cost")? {
        Value::Number(x) => Some(*x),
        Value::Null => None,
        Value::Text(_) => return Err("field `cost` is not a number".into()),
    };
    let Value::Text(status) = get("status")? else {
        return Err("field `status` is not a string".into());
    };
    Ok(Cell {
        row: index("row")?,
        col: index("col")?,
        r_target: number("r_target")?,
        horizon: number("horizon")?,
        cost,
        iterations: index("iterations")?,
        status: status.clone(),
    })
}

/// A value of a flat JSON object.
#[derive(Clone, Debug, PartialEq)]
enum Value {
    Number(f64),
    Text(String),
    Null,
}

/// A flat JSON object of numbers, strings and nulls (what [`cell_line`] writes).
fn parse_object(line: &str) -> Result<BTreeMap<String, Value>, String> {
    let mut chars = line.trim().chars().peekable();
    let mut fields = BTreeMap::new();
    if chars.next() != Some('{') {
        return Err("expected `{`".into());
    }
    loop {
        match chars.next() {
            Some('"') => {}
            Some('}') if fields.is_empty() => break,
            _ => return Err("expected a key".into()),
        }
        let key = parse_string(&mut chars)?;
        if chars.next() != Some(':') {
            return Err(format!("expected `:` after `{key}`"));
        }
        let value = if chars.peek() == Some(&'"') {
            chars.next();
            Value::Text(parse_string(&mut chars)?)
        } else {
            let raw: String =
                std::iter::from_fn(|| chars.next_if(|c| !matches!(c, ',' | '}'))).collect();
            match raw.as_str() {
                "null" => Value::Null,
                number => Value::Number(number.parse().map_err(|e| format!("`{key}`: {e}"))?),
            }
        };
        fields.insert(key, value);
        match chars.next() {
            Some(',') => {}
            Some('}') => break,
            _ => return Err("expected `,` or `}`".into()),
        }
    }
    Ok(fields)
}

/// The rest of a JSON string after its opening quote, unescaped.
fn parse_string(chars: &mut impl Iterator<Item = char>) -> Result<String, String> {
    let mut out = String::new();
    loop {
        match chars.next().ok_or("unterminated string")? {
            '"' => return Ok(out),
            '\\' => match chars.next().ok_or("unterminated escape")? {
                'u' => {
                    let hex: String = chars.by_ref().take(4).collect();
                    let code =
                        u32::from_str_radix(&hex, 16).map_err(|e| format!("\\u{hex}: {e}"))?;
                    out.push(char::from_u32(code).ok_or("invalid \\u escape")?);
                }
                c => out.push(c),
            },
            c => out.push(c),
        }
    }
}
