//! Mutation fuzzing of the readers of outside input: the HOA reader ([`Dba::from_hoa`]), the
//! sensing cache loader ([`SensingStrategy::load_json`]) and the model spec
//! ([`ModelSpec::build_arena`], [`ModelSpec::build_game`]).
//!
//! The oracle: a reader returns `Ok` or `Err` and never panics (checked with
//! `catch_unwind`), every error message is one line, no input takes longer than [`SLOW`] or
//! raises the peak memory by more than about [`MEMORY`], and an automaton or cache that was
//! accepted can be used (every state and letter stepped, every cached belief queried)
//! without a panic.
//!
//! Inputs are valid documents mutated by byte flips, insertions (random bytes and format
//! tokens), deletions, duplicated and swapped lines, splices of two documents, numbers replaced
//! by huge ones and runs of a nesting token. Every input is drawn from its own seeded RNG, so
//! a failure prints `(seed, iteration)` and the input, and is replayed exactly.
//!
//! Environment: `SENSYNTH_FUZZ_SECONDS` (time per target, default 2), `SENSYNTH_FUZZ_SEED`
//! (default 0), `SENSYNTH_FUZZ_TRACE=1` (print every iteration number first, to find the input
//! of a crash that aborts the process, such as a stack overflow). `fuzz/run.py rust` runs this
//! file for a given time and reads the `fuzz TARGET:` summary lines.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensynth_core::automaton::Dba;
use sensynth_core::game::spec::{
    Actions, Mask, ModelSpec, Observations, SensorSpec, SensorTable, SensorsSpec, Transitions,
};
use sensynth_core::game::{Game, Player, Sensor, Sensors, TurnGraph};
use sensynth_core::progress::{ProgressMode, ProgressTables};
use sensynth_core::sensing::SensingStrategy;
use sensynth_core::solve::solve_buchi;
use sensynth_core::{Error, StateSet};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// An input slower than this is a failure (the readers are linear or near it).
const SLOW: Duration = Duration::from_secs(2);

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .map_or(default, |v| v as u64)
}

fn seconds() -> Duration {
    let s = std::env::var("SENSYNTH_FUZZ_SECONDS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(2.0);
    Duration::from_secs_f64(s.max(0.0))
}

// ---------------------------------------------------------------------------------------------
// Mutations

const HOA_TOKENS: &[&str] = &[
    "HOA: v1\n",
    "States: ",
    "Start: ",
    "AP: ",
    "Alias: @a ",
    "@a",
    "Acceptance: 1 Inf(0)\n",
    "Acceptance: 0 t\n",
    "--BODY--\n",
    "--END--\n",
    "--ABORT--",
    "State: ",
    "[t]",
    "[f]",
    "[0 & !1]",
    "[0 | 1]",
    "{0}",
    "{0 1}",
    "\"",
    "\"a\nb\"",
    "\\",
    "/*",
    "*/",
    "&",
    "|",
    "!",
    "(",
    ")",
    "\n",
    "\r",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "99999999999999999999999",
];

const JSON_TOKENS: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "null",
    "true",
    "false",
    "0",
    "-1",
    "1.5",
    "1e400",
    "4294967295",
    "4294967296",
    "18446744073709551616",
    "\"s0\"",
    "\"s1\"",
    "\"a\\nb\"",
    "\"belief\"",
    "\"depth\"",
    "\"sensor\"",
    "\"entries\"",
    "\"\\ud800\"",
    "\\n",
    "\n",
];

const HUGE: &[&str] = &[
    "0",
    "1",
    "4294967294",
    "4294967295",
    "4294967296",
    "2147483648",
    "18446744073709551615",
    "18446744073709551616",
    "340282366920938463463374607431768211456",
    "1e400",
    "-1",
    "-9223372036854775809",
];

/// Runs of these nest (labels, JSON arrays): deep recursion.
const NESTING: &[&str] = &["!", "(", "[", "{\"a\":", "!(", "@a & "];

/// The byte ranges of the decimal numbers in `doc`.
fn numbers(doc: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < doc.len() {
        if doc[i].is_ascii_digit() {
            let s = i;
            while i < doc.len() && doc[i].is_ascii_digit() {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// The byte ranges of the lines of `doc` (with their line breaks).
fn lines(doc: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut s = 0;
    for (i, &b) in doc.iter().enumerate() {
        if b == b'\n' {
            out.push((s, i + 1));
            s = i + 1;
        }
    }
    if s < doc.len() {
        out.push((s, doc.len()));
    }
    out
}

fn pick<'a, T>(rng: &mut ChaCha8Rng, xs: &'a [T]) -> &'a T {
    &xs[rng.random_range(0..xs.len())]
}

/// One mutation of `doc` (`corpus` gives the second document of a splice).
fn mutate_once(rng: &mut ChaCha8Rng, doc: &mut Vec<u8>, corpus: &[Vec<u8>], tokens: &[&str]) {
    let len = doc.len();
    let at = |rng: &mut ChaCha8Rng| rng.random_range(0..=len);
    match rng.random_range(0..11) {
        0 if len > 0 => {
            let i = rng.random_range(0..len);
            doc[i] ^= 1 << rng.random_range(0..8);
        }
        1 if len > 0 => {
            let i = rng.random_range(0..len);
            doc[i] = rng.random();
        }
        2 => {
            let n = rng.random_range(1..8);
            let bytes: Vec<u8> = (0..n).map(|_| rng.random()).collect();
            let i = at(rng);
            doc.splice(i..i, bytes);
        }
        3 => {
            let t = pick(rng, tokens).as_bytes().to_vec();
            let i = at(rng);
            doc.splice(i..i, t);
        }
        4 if len > 0 => {
            let i = rng.random_range(0..len);
            let n = rng.random_range(1..=(len - i).min(32));
            doc.drain(i..i + n);
        }
        5 => {
            let ls = lines(doc);
            if !ls.is_empty() {
                let (s, e) = *pick(rng, &ls);
                let line = doc[s..e].to_vec();
                let times = if rng.random_bool(0.1) {
                    rng.random_range(2..200)
                } else {
                    1
                };
                let i = *pick(rng, &[s, e]);
                doc.splice(i..i, line.repeat(times));
            }
        }
        6 => {
            let ls = lines(doc);
            if ls.len() >= 2 {
                let (a, b) = (rng.random_range(0..ls.len()), rng.random_range(0..ls.len()));
                let (a, b) = (ls[a.min(b)], ls[a.max(b)]);
                if a != b {
                    let mut out = doc[..a.0].to_vec();
                    out.extend_from_slice(&doc[b.0..b.1]);
                    out.extend_from_slice(&doc[a.1..b.0]);
                    out.extend_from_slice(&doc[a.0..a.1]);
                    out.extend_from_slice(&doc[b.1..]);
                    *doc = out;
                }
            }
        }
        7 => {
            let other = pick(rng, corpus);
            let i = at(rng);
            let j = rng.random_range(0..=other.len());
            doc.truncate(i);
            doc.extend_from_slice(&other[j..]);
        }
        8 => {
            let ns = numbers(doc);
            if !ns.is_empty() {
                let (s, e) = *pick(rng, &ns);
                doc.splice(s..e, pick(rng, HUGE).bytes());
            }
        }
        9 => {
            let t = pick(rng, NESTING).as_bytes();
            let n = *pick(rng, &[10usize, 1_000, 20_000, 100_000]);
            let i = at(rng);
            doc.splice(i..i, t.repeat(n));
        }
        _ => {
            // Splice in a line of another document, keeping the rest.
            let other = pick(rng, corpus);
            let ls = lines(other);
            if !ls.is_empty() {
                let (s, e) = *pick(rng, &ls);
                let i = at(rng);
                doc.splice(i..i, other[s..e].to_vec());
            }
        }
    }
}

/// Longest input: runs of nesting tokens reach it, duplicated lines would go far beyond (the
/// readers are linear in the input, which is not what is tested).
const MAX_INPUT: usize = 1 << 20;

/// A mutated copy of a corpus document (1 to 4 mutations), at most [`MAX_INPUT`] bytes.
fn mutant(rng: &mut ChaCha8Rng, corpus: &[Vec<u8>], tokens: &[&str]) -> String {
    let mut doc = pick(rng, corpus).clone();
    for _ in 0..rng.random_range(1..=4) {
        mutate_once(rng, &mut doc, corpus, tokens);
        doc.truncate(MAX_INPUT);
    }
    String::from_utf8_lossy(&doc).into_owned()
}

// ---------------------------------------------------------------------------------------------
// The oracle

/// What one campaign saw; `failures` holds one description per failing input.
#[derive(Default)]
struct Stats {
    inputs: u64,
    ok: u64,
    errors: u64,
    failures: Vec<String>,
}

fn shown(input: &str) -> String {
    let s: String = input.chars().take(400).collect();
    format!("{s:?}{}", if input.len() > 400 { "..." } else { "" })
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(non-string panic)".into())
}

/// Check one result: no panic, one-line error, not slow. `ctx` names the input.
fn judge<T>(
    stats: &mut Stats,
    ctx: &str,
    input: &str,
    took: Duration,
    r: std::thread::Result<Result<T, Error>>,
) -> Option<T> {
    stats.inputs += 1;
    let fail = |stats: &mut Stats, what: String| {
        let line = format!("{ctx}: {what}; input {}", shown(input));
        println!("CRASH {line}");
        stats.failures.push(line);
    };
    if took > SLOW {
        fail(stats, format!("took {took:?}"));
    }
    match r {
        Err(p) => {
            fail(stats, format!("panicked: {}", panic_text(&*p)));
            None
        }
        Ok(Err(e)) => {
            stats.errors += 1;
            let msg = e.to_string();
            if msg.contains('\n') || msg.contains('\r') {
                fail(stats, format!("error message spans lines: {}", shown(&msg)));
            }
            None
        }
        Ok(Ok(v)) => {
            stats.ok += 1;
            Some(v)
        }
    }
}

/// Peak resident memory of the process so far, in bytes (Linux; 0 elsewhere).
fn peak_rss() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}

/// An input that raises the peak memory by more than this (plus 64 bytes per input byte: the
/// tokens) is a failure.
const MEMORY: u64 = 256 << 20;

/// Run `one(rng, stats, ctx)` on fresh seeded RNGs until the time budget is spent; `one`
/// returns its input, shown when the input used too much memory (checked if `check_memory`:
/// reading the peak costs more than a small input).
fn campaign(
    name: &str,
    check_memory: bool,
    mut one: impl FnMut(&mut ChaCha8Rng, &mut Stats, &str) -> String,
) {
    let seed = env_u64("SENSYNTH_FUZZ_SEED", 0);
    let trace = std::env::var("SENSYNTH_FUZZ_TRACE").is_ok_and(|v| v == "1");
    let budget = seconds();
    let start = Instant::now();
    let mut stats = Stats::default();
    let mut i: u64 = 0;
    // At least a few hundred inputs, however short the budget.
    while i < 200 || start.elapsed() < budget {
        if trace {
            println!("{name}: iteration {i}");
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let ctx = format!("{name} (seed {seed}, iteration {i})");
        let before = if check_memory { peak_rss() } else { 0 };
        let input = one(&mut rng, &mut stats, &ctx);
        let grown = if check_memory {
            peak_rss().saturating_sub(before)
        } else {
            0
        };
        if grown > MEMORY + 64 * input.len() as u64 {
            let line = format!(
                "{ctx}: the peak memory grew by {} MiB; input {}",
                grown >> 20,
                shown(&input)
            );
            println!("CRASH {line}");
            stats.failures.push(line);
        }
        i += 1;
    }
    println!(
        "fuzz {name}: {} inputs, {} ok, {} errors, {} failures in {:.1} s",
        stats.inputs,
        stats.ok,
        stats.errors,
        stats.failures.len(),
        start.elapsed().as_secs_f64()
    );
    assert!(
        stats.failures.is_empty(),
        "{} failing inputs, the first: {}",
        stats.failures.len(),
        stats.failures[0]
    );
}

// ---------------------------------------------------------------------------------------------
// HOA

const HOA_SEEDS: &[&str] = &[
    "HOA: v1\nname: \"G F a\"\nStates: 2\nStart: 0\nAP: 1 \"a\"\nacc-name: Buchi\n\
     Acceptance: 1 Inf(0)\nproperties: trans-labels explicit-labels state-acc complete\n\
     --BODY--\nState: 0\n[!0] 0\n[0] 1\nState: 1 {0}\n[!0] 0\n[0] 1\n--END--\n",
    "HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n\
     [0] 0 {0}\n[!0] 0\n--END--\n",
    "HOA: v1\nStates: 2\nStart: 0\nAP: 2 \"a\" \"b\"\nAlias: @x 0 & !1\nAlias: @y !@x\n\
     Acceptance: 1 Inf(0)\n--BODY--\nState: [@x] 0 \"zero\"\n1\nState: 1 {0}\n[@y] 0\n\
     [@x] 1 {0}\n--END--\n",
    "HOA: v1\nStates: 2\nStart: 0\nAP: 2 \"a\" \"b\"\nAcceptance: 1 Inf(0)\n--BODY--\n\
     State: 0\n0\n1\n0\n1\nState: 1 {0}\n1\n1\n0\n0\n--END--\n",
    "HOA: v1\n/* comment\nover lines */ name: \"x\\\"y\"\nStart: 0\nAP: 0\n\
     Acceptance: 0 t\n--BODY--\nState: 0\n[t] 0\n--END--\n",
    "HOA: v1\nname: \"GF charge & G !fall\"\nStates: 2\nStart: 0\nAP: 2 \"charge\" \"fall\"\n\
     acc-name: Buchi\nAcceptance: 1 Inf(0)\nproperties: trans-labels explicit-labels state-acc\n\
     --BODY--\nState: 0\n[!0 & !1] 0\n[0 & !1] 1\nState: 1 {0}\n[!0 & !1] 0\n[0 & !1] 1\n\
     --END--\n",
    "HOA: v1\nStates: 3\nStart: 0\nAP: 3 \"r1\" \"r2\" \"r3\"\nAcceptance: 1 Inf(0)\n\
     --BODY--\nState: 0\n[!0] 0\n[0] 1\nState: 1\n[!1 | 2] 1\n[1 & !2] 2 {0}\nState: 2 {0}\n\
     [(0 | 1) & !2] 0\n[!(0 | 1) | 2] 2\n--END--\n",
];

/// Step every state on every letter (at most 64) of an accepted automaton.
fn use_dba(d: &Dba) {
    let letters = 1u32 << d.aps.len().min(6);
    for q in 0..d.num_states() as u32 {
        for a in 0..letters {
            let _ = d.is_accepting(d.step(q, a));
        }
    }
}

fn parse_hoa(stats: &mut Stats, ctx: &str, text: &str) {
    let start = Instant::now();
    let r = catch_unwind(|| Dba::from_hoa(text));
    let took = start.elapsed();
    if let Some(d) = judge(stats, ctx, text, took, r) {
        if let Err(p) = catch_unwind(AssertUnwindSafe(|| use_dba(&d))) {
            let line = format!(
                "{ctx}: stepping an accepted automaton panicked: {}; input {}",
                panic_text(&*p),
                shown(text)
            );
            println!("CRASH {line}");
            stats.failures.push(line);
        }
    }
}

#[test]
fn fuzz_hoa_reader() {
    let corpus: Vec<Vec<u8>> = HOA_SEEDS.iter().map(|s| s.as_bytes().to_vec()).collect();
    for s in HOA_SEEDS {
        Dba::from_hoa(s).expect("every seed is a valid automaton");
    }
    campaign("hoa", true, |rng, stats, ctx| {
        let text = mutant(rng, &corpus, HOA_TOKENS);
        parse_hoa(stats, ctx, &text);
        text
    });
}

// ---------------------------------------------------------------------------------------------
// Sensing cache

/// k look-alike system states; only action i is safe at state i; k: win sink, k+1: loss. The
/// sensors tell the states apart (as in `engine.rs`).
fn guessing(k: u32, sensor_sets: &[&[u32]]) -> Arc<Game> {
    let n = k as usize + 2;
    let mut owner = vec![Player::System; k as usize];
    owner.extend([Player::Environment, Player::Environment]);
    let mut acc = vec![false; k as usize];
    acc.extend([true, false]);
    let (mut src, mut act, mut dst) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..k {
        for j in 0..k {
            src.push(i);
            act.push(j);
            dst.push(if i == j { k } else { k + 1 });
        }
    }
    src.extend([k, k + 1]);
    act.extend([0, 0]);
    dst.extend([k, k + 1]);
    let mut obs = vec![0u32; k as usize];
    obs.extend([1, 2]);
    let init: Vec<u32> = (0..k).collect();
    let tg = TurnGraph::new(
        owner,
        obs,
        &init,
        &src,
        &act,
        &dst,
        (0..k).map(|i| format!("a{i}")).collect(),
        vec!["e0".into()],
    )
    .expect("a valid turn graph");
    let sensors = Sensors {
        sensors: sensor_sets
            .iter()
            .enumerate()
            .map(|(i, s)| Sensor {
                name: format!("s{i}"),
                truth: StateSet::from_ids(n, s.iter().copied()),
                enabled: None,
            })
            .collect(),
        ..Sensors::none(n)
    };
    Arc::new(Game::new(tg, StateSet::from_bools(&acc), sensors).expect("a valid game"))
}

#[test]
fn fuzz_sensing_cache_loader() {
    let game = guessing(4, &[&[0, 1], &[0, 2], &[3]]);
    let sol = solve_buchi(&game);
    let tables = ProgressTables::new(&sol);
    let mut full = SensingStrategy::new(ProgressMode::Paper, 10_000);
    let beliefs: Vec<Vec<u32>> = vec![
        vec![0, 1, 2, 3],
        vec![0, 1],
        vec![2, 3],
        vec![1, 3],
        vec![0],
        vec![0, 2, 3],
    ];
    for b in &beliefs {
        full.query(&game, &tables, b);
    }
    let seeds = [
        full.to_json(&game),
        SensingStrategy::new(ProgressMode::Paper, 10_000).to_json(&game),
    ];
    assert!(seeds[0].contains("\"depth\":2"), "{}", seeds[0]);
    let corpus: Vec<Vec<u8>> = seeds.iter().map(|s| s.as_bytes().to_vec()).collect();
    campaign("cache", true, |rng, stats, ctx| {
        let text = mutant(rng, &corpus, JSON_TOKENS);
        let mut s = SensingStrategy::new(ProgressMode::Paper, 10_000);
        let start = Instant::now();
        let r = catch_unwind(AssertUnwindSafe(|| s.load_json(&game, &text)));
        if judge(stats, ctx, &text, start.elapsed(), r).is_some() {
            // A loaded library is used as it stands: every query must still answer.
            let q = catch_unwind(AssertUnwindSafe(|| {
                for b in &beliefs {
                    s.query(&game, &tables, b);
                }
            }));
            if let Err(p) = q {
                let line = format!(
                    "{ctx}: querying a loaded cache panicked: {}; input {}",
                    panic_text(&*p),
                    shown(&text)
                );
                println!("CRASH {line}");
                stats.failures.push(line);
            }
        }
        text
    });
}

// ---------------------------------------------------------------------------------------------
// Model spec

const NAMES: &[&str] = &["a", "b", "go", "x", "", "é", "a", "s", "t"];
const BAD_NAMES: &[&str] = &["a\nb", "line\rbreak", "tab\t"];

fn name(rng: &mut ChaCha8Rng) -> String {
    if rng.random_bool(0.02) {
        pick(rng, BAD_NAMES).to_string()
    } else {
        pick(rng, NAMES).to_string()
    }
}

fn id(rng: &mut ChaCha8Rng, n: usize) -> i64 {
    // Mostly valid, so that the checks after the first bad id are reached too.
    match rng.random_range(0..60) {
        0 => -1,
        1 => i64::MAX,
        2 => i64::MIN,
        3 => u32::MAX as i64,
        4 => n as i64,
        _ => rng.random_range(0..n.max(1) as i64),
    }
}

fn len(rng: &mut ChaCha8Rng, n: usize) -> usize {
    if rng.random_bool(0.97) {
        n
    } else {
        rng.random_range(0..=n + 2)
    }
}

fn mask(rng: &mut ChaCha8Rng, n: usize) -> Mask {
    match rng.random_range(0..3) {
        0 => Mask::Bools((0..len(rng, n)).map(|_| rng.random()).collect()),
        1 => Mask::Ids((0..rng.random_range(0..4)).map(|_| id(rng, n)).collect()),
        _ => Mask::Name(name(rng)),
    }
}

/// A random, mostly well-formed spec of at most 6 states.
fn random_spec(rng: &mut ChaCha8Rng) -> ModelSpec {
    let n = rng.random_range(0..6usize);
    let sys_actions: Vec<String> = (0..rng.random_range(0..3)).map(|_| name(rng)).collect();
    let env_actions: Vec<String> = (0..rng.random_range(0..3)).map(|_| name(rng)).collect();
    let transitions = if rng.random_bool(0.8) {
        let owner: Vec<i64> = (0..n)
            .map(|_| {
                if rng.random_bool(0.02) {
                    *pick(rng, &[0, 3, -1, i64::MAX])
                } else {
                    rng.random_range(1..=2)
                }
            })
            .collect();
        let m = rng.random_range(0..8);
        let action = if rng.random_bool(0.5) {
            Actions::Ids((0..len(rng, m)).map(|_| id(rng, 3)).collect())
        } else {
            Actions::Names((0..len(rng, m)).map(|_| name(rng)).collect())
        };
        Transitions::Edges {
            owner,
            src: (0..m).map(|_| id(rng, n)).collect(),
            action,
            dst: (0..len(rng, m)).map(|_| id(rng, n)).collect(),
            prob: None,
        }
    } else {
        let (r, k) = (rng.random_range(0..4usize), rng.random_range(0..4usize));
        let table = |rng: &mut ChaCha8Rng, rows: usize, cols: usize, bound: usize| {
            (0..len(rng, rows * cols))
                .map(|_| {
                    if rng.random_bool(0.3) {
                        -1
                    } else {
                        id(rng, bound)
                    }
                })
                .collect()
        };
        Transitions::Components {
            num_sys: r,
            num_env: k,
            sys_next: table(rng, r, sys_actions.len(), r),
            env_next: table(rng, k, env_actions.len(), k),
            env_random: rng.random_bool(0.5),
        }
    };
    let n_all = match &transitions {
        Transitions::Edges { owner, .. } => owner.len(),
        Transitions::Edges32 { owner, .. } => owner.len(),
        Transitions::Components {
            num_sys, num_env, ..
        } => 2 * num_sys * num_env,
    };
    let observations = match rng.random_range(0..3) {
        0 => Observations::Complete,
        1 => Observations::Ids((0..len(rng, n_all)).map(|_| id(rng, 3)).collect()),
        _ => Observations::Observable(vec![name(rng)]),
    };
    let sensors = if rng.random_bool(0.7) {
        SensorsSpec::List(
            (0..rng.random_range(0..3))
                .map(|_| SensorSpec {
                    name: name(rng),
                    truth: mask(rng, n_all),
                    enabled: rng.random_bool(0.5).then(|| mask(rng, n_all)),
                })
                .collect(),
        )
    } else {
        let m = rng.random_range(0..3);
        let cols = rng.random_range(0..4);
        let keys = |rng: &mut ChaCha8Rng| (0..len(rng, n_all)).map(|_| id(rng, cols)).collect();
        let with_enabled = rng.random_bool(0.5);
        SensorsSpec::Table(SensorTable {
            names: (0..m).map(|_| name(rng)).collect(),
            truth: (0..len(rng, m * cols)).map(|_| rng.random()).collect(),
            truth_cols: cols,
            truth_key: keys(rng),
            enabled: (with_enabled || rng.random_bool(0.1)).then(|| {
                (
                    (0..len(rng, m * cols)).map(|_| rng.random()).collect(),
                    cols,
                )
            }),
            enable_key: (with_enabled || rng.random_bool(0.1)).then(|| keys(rng)),
        })
    };
    ModelSpec {
        transitions,
        sys_actions,
        env_actions,
        initial: (0..rng.random_range(0..3))
            .map(|_| id(rng, n_all))
            .collect(),
        props: (0..rng.random_range(0..3))
            .map(|_| (name(rng), mask(rng, n_all)))
            .collect(),
        predicates: (0..rng.random_range(0..2))
            .map(|_| (name(rng), mask(rng, n_all)))
            .collect(),
        observations,
        sensors,
        state_names: rng
            .random_bool(0.3)
            .then(|| (0..len(rng, n_all)).map(|_| name(rng)).collect()),
    }
}

#[test]
fn fuzz_model_spec() {
    // Specs of at most 6 states: no memory check.
    campaign("spec", false, |rng, stats, ctx| {
        let spec = random_spec(rng);
        let accepting = mask(rng, 6);
        let shown_spec = format!("{spec:?}");
        let start = Instant::now();
        let r = catch_unwind(|| spec.build_arena().map(|_| ()));
        judge(stats, ctx, &shown_spec, start.elapsed(), r);
        let start = Instant::now();
        let r = catch_unwind(|| spec.build_game(&accepting, None).map(|_| ()));
        judge(stats, ctx, &shown_spec, start.elapsed(), r);
        shown_spec
    });
}

// ---------------------------------------------------------------------------------------------
// Fixed regressions found by the campaigns above (kept here as whole-reader checks; the unit
// tests beside the code pin each fix).

/// Every input must give `Err` with a one-line message, without a panic.
fn rejects_in_one_line(text: &str) {
    let mut stats = Stats::default();
    parse_hoa(&mut stats, "regression", text);
    assert!(stats.failures.is_empty(), "{}", stats.failures[0]);
    assert_eq!(stats.errors, 1, "expected an error for {}", shown(text));
}

#[test]
fn deep_labels_are_errors_not_stack_overflows() {
    let head = "HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nAcceptance: 1 Inf(0)\n--BODY--\n\
                State: 0\n[";
    for run in ["!", "(", "!("] {
        rejects_in_one_line(&format!("{head}{}0] 0\n--END--\n", run.repeat(200_000)));
    }
}
