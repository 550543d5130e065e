//! Fuzzing of spec parsing and planning (issue 11): mutated TOML specs, grown from the
//! committed `sweeps/*.toml` and the corpus in `tests/fuzz/corpus/`, through every
//! parse and plan step of sweep and ensemble specs. Asserted: no panic, and every
//! refusal is one line (no control character in its `Display`). The generator is a
//! seeded SplitMix64, so the cases are the same on every run; `FUZZ_CASES` and
//! `FUZZ_SEED` in the environment change the budget and the seed for a longer hunt.

use kirchhoff_sweep::ensemble;
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::zones::check_size;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

/// The seeds: the committed specs and the fuzz corpus.
const CORPUS: &[(&str, &str)] = &[
    ("zones.toml", include_str!("../../../sweeps/zones.toml")),
    (
        "throughput.toml",
        include_str!("../../../sweeps/throughput.toml"),
    ),
    (
        "ensemble-zone7.toml",
        include_str!("../../../sweeps/ensemble-zone7.toml"),
    ),
    ("body-grid.toml", include_str!("fuzz/corpus/body-grid.toml")),
    ("tensor.toml", include_str!("fuzz/corpus/tensor.toml")),
    ("logspace.toml", include_str!("fuzz/corpus/logspace.toml")),
    (
        "ensemble-small.toml",
        include_str!("fuzz/corpus/ensemble-small.toml"),
    ),
];

/// Values put in place of a key's value: extreme numbers, wrong types, long and odd
/// strings.
const VALUES: &[&str] = &[
    "0",
    "-0",
    "-0.0",
    "1e-320",
    "-1e-320",
    "1e-300",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "1",
    "2",
    "3",
    "-1",
    "0.5",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551615",
    "99999999999999999999999",
    "1000001",
    "10000001",
    "100000001",
    "true",
    "\"\"",
    "\"all\"",
    "\"T_a\"",
    "\"F_zz\"",
    "\"?,?,?\"",
    "\"+?,0,-?\"",
    "\"1,2\"",
    "\"1e308,1e308,1e308\"",
    "\"nan,0,0\"",
    "\"0,0,0\"",
    "\"l_c\"",
    "\"p_q\"",
    "\"a/b\"",
    "\"..\"",
    "\"ζ€🦀 名前\"",
    "\"line\\nbreak\"",
    "\"tab\\there\"",
    "\"bell\\u0007 esc\\u001b[31m\"",
    "\"\"\"multi\nline\"\"\"",
    "'literal\\n'",
    "[]",
    "[1.0]",
    "[0.0, 1.0, 3]",
    "[1.0, 2.0, 0]",
    "[2.0, 1.0, 3]",
    "[1e308, -1e308, 2]",
    "[-1.0, 2.0, 5]",
    "[1.0, 1.0, 1.0]",
    "[1.0, \"x\", 2]",
    "[1.0, 2.0, 99999999999]",
    "[[1.0]]",
    "{}",
    "{ linspace = [1.0, 2.0, 3] }",
    "{ logspace = [0.0, 2.0, 3] }",
    "{ values = [] }",
    "{ values = [1.0, nan] }",
    "{ linspace = [1.0, 2.0, 3], values = [1.0] }",
    "{ linspace = [1.0, 2.0, 100000000] }",
    "{ linspace = [0.1, 1.1, 18446744073709551615] }",
    "{ foo = 1 }",
    "1979-05-27T07:32:00Z",
];

/// Keys inserted or renamed to.
const KEYS: &[&str] = &[
    "energy",
    "modes",
    "name",
    "a",
    "b",
    "c",
    "rho_s",
    "rho_f",
    "m",
    "i",
    "linspace",
    "logspace",
    "values",
    "existence",
    "end_points",
    "end_min",
    "rtol",
    "boundary_rtol",
    "boundary_r_tol",
    "dir",
    "min_width",
    "t_end",
    "samples",
    "lyapunov",
    "lyapunov_t_end",
    "lyapunov_interval",
    "p_dot_p",
    "l_dot_p",
    "label",
    "p",
    "l",
    "p_dir",
    "l_dir",
    "vary",
    "grid",
    "targets",
    "x",
    "ÿ",
    "\"quoted key\"",
    "\"new\\nline\"",
    "a.b",
    "body.a",
];

/// Lines inserted as they are: headers, comments, odd characters.
const LINES: &[&str] = &[
    "[body]",
    "[ratio]",
    "[tolerances]",
    "[output]",
    "[zones]",
    "[targets]",
    "[[member]]",
    "[body.a]",
    "[ratio.linspace]",
    "[[body]]",
    "# energy = 5 [body] a comment with = and [ratio]",
    "   # indented = comment",
    "",
    "=",
    "[",
    "\"",
    "a = 1 = 2",
    "key with spaces = 1",
    "\u{0}",
    "\r",
    "\u{1b}[2J",
    "\u{feff}energy = 1",
];

/// SplitMix64: small, seeded, the same sequence everywhere.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn pick<'a>(&mut self, v: &[&'a str]) -> &'a str {
        v[self.below(v.len())]
    }
}

/// One random edit of the spec's lines.
fn mutate(rng: &mut Rng, lines: &mut Vec<String>) {
    let n = lines.len().max(1);
    let at = rng.below(n).min(lines.len());
    match rng.below(10) {
        // delete a line
        0 if !lines.is_empty() => {
            lines.remove(at.min(lines.len() - 1));
        }
        // duplicate a line (a duplicate key or table)
        1 if !lines.is_empty() => {
            let l = lines[at.min(lines.len() - 1)].clone();
            lines.insert(at, l);
        }
        // change a value
        2..=4 => {
            if let Some(k) = lines
                .iter()
                .enumerate()
                .filter(|(_, l)| l.contains('='))
                .map(|(k, _)| k)
                .nth(rng.below(n))
                .or_else(|| lines.iter().position(|l| l.contains('=')))
            {
                let key = lines[k].split('=').next().unwrap_or("").to_string();
                lines[k] = format!("{key}= {}", rng.pick(VALUES));
            }
        }
        // add a key with a value
        5 => lines.insert(at, format!("{} = {}", rng.pick(KEYS), rng.pick(VALUES))),
        // rename a key
        6 => {
            if let Some(l) = lines.get_mut(at)
                && let Some((_, v)) = l.split_once('=')
            {
                *l = format!("{} ={v}", KEYS[(at * 7 + v.len()) % KEYS.len()]);
            }
        }
        // insert a header, a comment or odd characters
        7 => lines.insert(at, rng.pick(LINES).to_string()),
        // a long string, or a control character inside a line
        8 => {
            if rng.below(2) == 0 {
                let long = "x".repeat(1 + rng.below(20_000));
                lines.insert(at, format!("{} = \"{long}\"", rng.pick(KEYS)));
            } else if let Some(l) = lines.get_mut(at) {
                let cut = l.char_indices().map(|(k, _)| k).nth(rng.below(l.len() + 1));
                let c = ['\u{0}', '\u{7}', '\t', '\r', '\u{1b}', '\u{85}', '\u{7f}'][rng.below(7)];
                l.insert(cut.unwrap_or(l.len()), c);
            }
        }
        // cut the text short
        _ => lines.truncate(at),
    }
}

/// Every step of reading a sweep or an ensemble spec; the refusals' messages.
fn refusals(text: &str) -> Vec<String> {
    let path = Path::new("fuzz.toml");
    let mut errors = vec![];
    match SpecFile::parse(path, text.to_string()) {
        Err(e) => errors.push(e.to_string()),
        Ok(spec) => match Plan::from_spec(&spec, None) {
            Err(e) => errors.push(e.to_string()),
            Ok(plan) => {
                if let Err(e) = check_size(&plan) {
                    errors.push(spec.locate(e).to_string());
                }
            }
        },
    }
    match ensemble::parse_spec(path, text) {
        Err(e) => errors.push(e.to_string()),
        Ok(spec) => {
            let steps = || -> kirchhoff_sweep::Result<()> {
                spec.validate(path, text)?;
                spec.output_name(path, text)?;
                let body = spec.body(path, text)?;
                ensemble::plan(path, text, &spec, &body)?;
                Ok(())
            };
            if let Err(e) = steps() {
                errors.push(e.to_string());
            }
        }
    }
    errors
}

fn env_or(key: &str, default: u64) -> u64 {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn fuzz_spec_parse_and_plan() {
    let cases = env_or("FUZZ_CASES", 40000);
    let seed = env_or("FUZZ_SEED", 0x6b69_7263_6868_6f66);
    let started = std::time::Instant::now();
    let mut rng = Rng(seed);
    // specs accepted as a sweep or as an ensemble (every text is refused as one of them)
    let mut accepted = 0;
    for case in 0..cases {
        let (name, seed_text) = CORPUS[rng.below(CORPUS.len())];
        let mut lines: Vec<String> = seed_text.lines().map(str::to_string).collect();
        // cross-over: a line from another spec of the corpus now and then
        if rng.below(4) == 0 {
            let other: Vec<&str> = CORPUS[rng.below(CORPUS.len())].1.lines().collect();
            if !other.is_empty() {
                let l = other[rng.below(other.len())].to_string();
                let at = rng.below(lines.len() + 1);
                lines.insert(at, l);
            }
        }
        for _ in 0..1 + rng.below(4) {
            mutate(&mut rng, &mut lines);
        }
        let text = lines.join("\n");
        let result = catch_unwind(AssertUnwindSafe(|| refusals(&text)));
        let errors = result
            .unwrap_or_else(|_| panic!("case {case} (from {name}) panicked on the spec:\n{text}"));
        for e in &errors {
            assert!(
                !e.is_empty() && !e.chars().any(char::is_control),
                "case {case} (from {name}): a refusal that is not one line: {e:?}\nspec:\n{text}"
            );
        }
        accepted += usize::from(errors.len() < 2);
    }
    // the generator reaches both the refusals and the plans
    let cases = cases as usize;
    assert!(
        accepted > cases / 20 && accepted < cases - cases / 4,
        "{accepted} of {cases} accepted"
    );
    eprintln!(
        "{cases} fuzzed specs, {accepted} accepted, in {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn corpus_is_valid() {
    // the seeds themselves parse and plan as one kind of spec or the other
    for (name, text) in CORPUS {
        assert!(refusals(text).len() == 1, "{name}: {:?}", refusals(text));
    }
}
