//! Reader for HOA v1 documents describing deterministic Büchi automata.
//!
//! Accepted: explicit labels (`[0 & !1]`, `t`, `f`, aliases `@a`), state labels, implicit
//! labels (the i-th edge of a state reads letter i), state-based or transition-based marks of
//! one acceptance set, with `Acceptance: 1 Inf(0)` (or `0 t`, everything accepting, or `0 f`).
//! Rejected with a clear error: several initial states, universal branching, two edges of one
//! state reading a common letter (not deterministic), any other acceptance condition.
//! Missing letters go to a rejecting sink, so the result is complete; transition-based
//! acceptance is turned into state-based acceptance by remembering whether the last edge was
//! accepting (at most doubling the states).

use super::dba::{Dba, MAX_APS};
use crate::error::{Error, Result};
use std::collections::HashMap;

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Header(String),
    Str(String),
    Int(u64),
    Ident(String),
    Alias(String),
    Punct(char),
    Body,
    End,
    Abort,
}

fn tokenize(text: &str) -> Result<Vec<(Tok, usize)>> {
    let mut out = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    let mut line = 1;
    while i < chars.len() {
        let c = chars[i];
        if c == '\n' {
            line += 1;
            i += 1;
        } else if c.is_whitespace() {
            i += 1;
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            i += 2;
            while i + 1 < chars.len() && !(chars[i] == '*' && chars[i + 1] == '/') {
                if chars[i] == '\n' {
                    line += 1;
                }
                i += 1;
            }
            i += 2;
        } else if c == '"' {
            let start_line = line;
            let mut s = String::new();
            i += 1;
            loop {
                match chars.get(i) {
                    None => {
                        return Err(Error::HoaParse {
                            line: start_line,
                            msg: "unterminated string".into(),
                        })
                    }
                    Some('"') => {
                        i += 1;
                        break;
                    }
                    Some('\\') => {
                        if let Some(&n) = chars.get(i + 1) {
                            s.push(n);
                        }
                        i += 2;
                    }
                    Some(&ch) => {
                        if ch == '\n' {
                            line += 1;
                        }
                        s.push(ch);
                        i += 1;
                    }
                }
            }
            out.push((Tok::Str(s), start_line));
        } else if c.is_ascii_digit() {
            let mut v: u64 = 0;
            while i < chars.len() && chars[i].is_ascii_digit() {
                v = v
                    .saturating_mul(10)
                    .saturating_add(chars[i] as u64 - '0' as u64);
                i += 1;
            }
            out.push((Tok::Int(v), line));
        } else if c == '-' && text_at(&chars, i, "--BODY--") {
            out.push((Tok::Body, line));
            i += 8;
        } else if c == '-' && text_at(&chars, i, "--END--") {
            out.push((Tok::End, line));
            i += 7;
        } else if c == '-' && text_at(&chars, i, "--ABORT--") {
            out.push((Tok::Abort, line));
            i += 9;
        } else if c == '@' {
            let mut s = String::new();
            i += 1;
            while i < chars.len()
                && (chars[i].is_alphanumeric() || chars[i] == '_' || chars[i] == '-')
            {
                s.push(chars[i]);
                i += 1;
            }
            out.push((Tok::Alias(s), line));
        } else if c.is_alphabetic() || c == '_' {
            let mut s = String::new();
            while i < chars.len()
                && (chars[i].is_alphanumeric() || chars[i] == '_' || chars[i] == '-')
            {
                s.push(chars[i]);
                i += 1;
            }
            if chars.get(i) == Some(&':') {
                i += 1;
                out.push((Tok::Header(s), line));
            } else {
                out.push((Tok::Ident(s), line));
            }
        } else if "[]{}()!&|".contains(c) {
            out.push((Tok::Punct(c), line));
            i += 1;
        } else {
            return Err(Error::HoaParse {
                line,
                msg: format!("unexpected character '{c}'"),
            });
        }
    }
    Ok(out)
}

fn text_at(chars: &[char], i: usize, pat: &str) -> bool {
    pat.chars()
        .enumerate()
        .all(|(j, p)| chars.get(i + j) == Some(&p))
}

#[derive(Clone, Debug)]
enum Label {
    True,
    False,
    Ap(usize),
    Not(Box<Label>),
    And(Box<Label>, Box<Label>),
    Or(Box<Label>, Box<Label>),
}

impl Label {
    fn eval(&self, letter: u32) -> bool {
        match self {
            Label::True => true,
            Label::False => false,
            Label::Ap(i) => (letter >> i) & 1 == 1,
            Label::Not(a) => !a.eval(letter),
            Label::And(a, b) => a.eval(letter) && b.eval(letter),
            Label::Or(a, b) => a.eval(letter) || b.eval(letter),
        }
    }
}

struct Parser {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    num_aps: usize,
    aliases: HashMap<String, Label>,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }
    fn line(&self) -> usize {
        self.toks
            .get(self.pos)
            .or(self.toks.last())
            .map_or(1, |t| t.1)
    }
    fn err<T>(&self, msg: impl Into<String>) -> Result<T> {
        Err(Error::HoaParse {
            line: self.line(),
            msg: msg.into(),
        })
    }
    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.pos).map(|t| t.0.clone());
        self.pos += 1;
        t
    }
    fn expect_punct(&mut self, c: char) -> Result<()> {
        match self.next() {
            Some(Tok::Punct(p)) if p == c => Ok(()),
            other => {
                self.pos -= 1;
                self.err(format!(
                    "expected '{c}', found {}",
                    describe(other.as_ref())
                ))
            }
        }
    }
    fn int(&mut self, what: &str) -> Result<u64> {
        match self.next() {
            Some(Tok::Int(v)) => Ok(v),
            other => {
                self.pos -= 1;
                self.err(format!(
                    "expected {what} (an integer), found {}",
                    describe(other.as_ref())
                ))
            }
        }
    }

    fn label_or(&mut self) -> Result<Label> {
        let mut l = self.label_and()?;
        while self.peek() == Some(&Tok::Punct('|')) {
            self.pos += 1;
            let r = self.label_and()?;
            l = Label::Or(Box::new(l), Box::new(r));
        }
        Ok(l)
    }
    fn label_and(&mut self) -> Result<Label> {
        let mut l = self.label_not()?;
        while self.peek() == Some(&Tok::Punct('&')) {
            self.pos += 1;
            let r = self.label_not()?;
            l = Label::And(Box::new(l), Box::new(r));
        }
        Ok(l)
    }
    fn label_not(&mut self) -> Result<Label> {
        match self.next() {
            Some(Tok::Punct('!')) => Ok(Label::Not(Box::new(self.label_not()?))),
            Some(Tok::Punct('(')) => {
                let l = self.label_or()?;
                self.expect_punct(')')?;
                Ok(l)
            }
            Some(Tok::Ident(s)) if s == "t" => Ok(Label::True),
            Some(Tok::Ident(s)) if s == "f" => Ok(Label::False),
            Some(Tok::Int(v)) => {
                if v as usize >= self.num_aps {
                    self.pos -= 1;
                    return self.err(format!(
                        "label uses proposition {v}, but only {} are declared",
                        self.num_aps
                    ));
                }
                Ok(Label::Ap(v as usize))
            }
            Some(Tok::Alias(a)) => match self.aliases.get(&a) {
                Some(l) => Ok(l.clone()),
                None => {
                    self.pos -= 1;
                    self.err(format!("unknown alias @{a}"))
                }
            },
            other => {
                self.pos -= 1;
                self.err(format!(
                    "expected a label, found {}",
                    describe(other.as_ref())
                ))
            }
        }
    }
    fn acc_marks(&mut self) -> Result<Vec<u64>> {
        let mut v = Vec::new();
        if self.peek() == Some(&Tok::Punct('{')) {
            self.pos += 1;
            loop {
                match self.next() {
                    Some(Tok::Punct('}')) => break,
                    Some(Tok::Int(x)) => v.push(x),
                    other => {
                        self.pos -= 1;
                        return self.err(format!(
                            "expected an acceptance set number or '}}', found {}",
                            describe(other.as_ref())
                        ));
                    }
                }
            }
        }
        Ok(v)
    }
}

fn describe(t: Option<&Tok>) -> String {
    match t {
        None => "end of input".into(),
        Some(Tok::Header(h)) => format!("header '{h}:'"),
        Some(Tok::Str(s)) => format!("string \"{s}\""),
        Some(Tok::Int(v)) => format!("{v}"),
        Some(Tok::Ident(s)) => format!("'{s}'"),
        Some(Tok::Alias(s)) => format!("@{s}"),
        Some(Tok::Punct(c)) => format!("'{c}'"),
        Some(Tok::Body) => "--BODY--".into(),
        Some(Tok::End) => "--END--".into(),
        Some(Tok::Abort) => "--ABORT--".into(),
    }
}

struct Edge {
    label: Option<Label>,
    dst: u64,
    acc: bool,
}

/// Parse a HOA document into a complete, state-based [`Dba`].
pub fn parse(text: &str) -> Result<Dba> {
    let toks = tokenize(text)?;
    let mut p = Parser {
        toks,
        pos: 0,
        num_aps: 0,
        aliases: HashMap::new(),
    };
    match p.next() {
        Some(Tok::Header(h)) if h == "HOA" => {}
        _ => {
            p.pos = 0;
            return p.err("a HOA document starts with 'HOA: v1'");
        }
    }
    p.next();
    let mut num_states: Option<u64> = None;
    let mut starts: Vec<u64> = Vec::new();
    let mut aps: Vec<String> = Vec::new();
    let mut acceptance: Option<(u64, String)> = None;
    loop {
        match p.next() {
            Some(Tok::Body) => break,
            Some(Tok::Header(h)) => match h.as_str() {
                "States" => num_states = Some(p.int("the number of states")?),
                "Start" => {
                    starts.push(p.int("an initial state")?);
                    if p.peek() == Some(&Tok::Punct('&')) {
                        return Err(Error::NotDeterministic {
                            detail: "universal initial state (alternating automaton)".into(),
                        });
                    }
                }
                "AP" => {
                    let n = p.int("the number of propositions")? as usize;
                    for _ in 0..n {
                        match p.next() {
                            Some(Tok::Str(s)) => aps.push(s),
                            other => {
                                p.pos -= 1;
                                return p.err(format!(
                                    "expected a proposition name, found {}",
                                    describe(other.as_ref())
                                ));
                            }
                        }
                    }
                    p.num_aps = n;
                }
                "Alias" => {
                    let name = match p.next() {
                        Some(Tok::Alias(a)) => a,
                        _ => return p.err("expected an alias name after 'Alias:'"),
                    };
                    let l = p.label_or()?;
                    p.aliases.insert(name, l);
                }
                "Acceptance" => {
                    let n = p.int("the number of acceptance sets")?;
                    let mut cond = String::new();
                    while let Some(t) = p.peek() {
                        match t {
                            Tok::Header(_) | Tok::Body => break,
                            Tok::Ident(s) => cond.push_str(s),
                            Tok::Int(v) => cond.push_str(&v.to_string()),
                            Tok::Punct(c) => cond.push(*c),
                            _ => return p.err("unexpected token in the acceptance condition"),
                        }
                        p.pos += 1;
                    }
                    acceptance = Some((n, cond));
                }
                _ => {
                    // Other headers (name, tool, properties, acc-name...) carry nothing we need.
                    while let Some(t) = p.peek() {
                        if matches!(t, Tok::Header(_) | Tok::Body) {
                            break;
                        }
                        p.pos += 1;
                    }
                }
            },
            Some(Tok::Abort) => return p.err("the document was aborted (--ABORT--)"),
            other => {
                p.pos -= 1;
                return p.err(format!(
                    "expected a header or --BODY--, found {}",
                    describe(other.as_ref())
                ));
            }
        }
    }
    let all_accepting = match &acceptance {
        None => return p.err("missing 'Acceptance:' header"),
        Some((1, c)) if c == "Inf(0)" => false,
        Some((0, c)) if c == "t" => true,
        Some((0, c)) if c == "f" => false,
        Some((n, c)) => {
            return Err(Error::NotBuchi {
                acceptance: format!("{n} {c}"),
            })
        }
    };
    if starts.len() > 1 {
        return Err(Error::NotDeterministic {
            detail: format!("{} initial states", starts.len()),
        });
    }
    let Some(&start) = starts.first() else {
        return p.err("missing 'Start:' header (no initial state)");
    };
    if aps.len() > MAX_APS {
        return Err(Error::BudgetExceeded {
            what: format!("automaton alphabet ({} propositions)", aps.len()),
            limit: MAX_APS as u64,
        });
    }
    // Body.
    let mut states: Vec<(bool, Vec<Edge>)> = Vec::new();
    let mut declared: HashMap<u64, usize> = HashMap::new();
    let mut order: Vec<u64> = Vec::new();
    loop {
        match p.next() {
            Some(Tok::End) => break,
            Some(Tok::Header(h)) if h == "State" => {
                let state_label = if p.peek() == Some(&Tok::Punct('[')) {
                    p.pos += 1;
                    let l = p.label_or()?;
                    p.expect_punct(']')?;
                    Some(l)
                } else {
                    None
                };
                let id = p.int("a state number")?;
                if declared.contains_key(&id) {
                    return p.err(format!("state {id} is declared twice"));
                }
                if let Some(Tok::Str(_)) = p.peek() {
                    p.pos += 1;
                }
                let marks = p.acc_marks()?;
                let state_acc = marks.contains(&0);
                let mut edges = Vec::new();
                loop {
                    match p.peek() {
                        Some(Tok::Header(_)) | Some(Tok::End) | None => break,
                        _ => {}
                    }
                    let label = if p.peek() == Some(&Tok::Punct('[')) {
                        p.pos += 1;
                        let l = p.label_or()?;
                        p.expect_punct(']')?;
                        Some(l)
                    } else {
                        state_label.clone()
                    };
                    let dst = p.int("a target state")?;
                    if p.peek() == Some(&Tok::Punct('&')) {
                        return Err(Error::NotDeterministic {
                            detail: format!(
                                "state {id} has a universal edge (alternating automaton)"
                            ),
                        });
                    }
                    let m = p.acc_marks()?;
                    edges.push(Edge {
                        label,
                        dst,
                        acc: m.contains(&0),
                    });
                }
                declared.insert(id, states.len());
                order.push(id);
                states.push((state_acc, edges));
            }
            other => {
                p.pos -= 1;
                return p.err(format!(
                    "expected 'State:' or --END--, found {}",
                    describe(other.as_ref())
                ));
            }
        }
    }
    if let Some(n) = num_states {
        if let Some(&bad) = order.iter().find(|&&s| s >= n) {
            return Err(Error::HoaParse {
                line: 1,
                msg: format!("state {bad} is not below States: {n}"),
            });
        }
    }
    let n_decl = num_states.map_or(order.len() as u64, |n| n.max(order.len() as u64)) as usize;
    if start as usize >= n_decl.max(1) {
        return Err(Error::HoaParse {
            line: 1,
            msg: format!("initial state {start} does not exist"),
        });
    }
    // Dense ids are the HOA numbers; undeclared but referenced states have no edges.
    let k = aps.len();
    let letters = 1u32 << k;
    let mut max_id = n_decl.saturating_sub(1);
    for (_, edges) in &states {
        for e in edges {
            max_id = max_id.max(e.dst as usize);
        }
    }
    let n = max_id + 1;
    if num_states.is_some_and(|ns| n as u64 > ns) {
        return Err(Error::HoaParse {
            line: 1,
            msg: format!(
                "an edge goes to state {max_id}, not below States: {}",
                num_states.unwrap_or(0)
            ),
        });
    }
    const NONE: u32 = u32::MAX;
    let mut table = vec![NONE; n << k];
    let mut edge_acc = vec![false; n << k];
    let mut state_acc = vec![all_accepting; n];
    let mut any_edge_marks = false;
    for (idx, (sacc, edges)) in states.iter().enumerate() {
        let h = order[idx] as usize;
        state_acc[h] = state_acc[h] || *sacc;
        for (ei, e) in edges.iter().enumerate() {
            any_edge_marks |= e.acc;
            let matches: Vec<u32> = match &e.label {
                Some(l) => (0..letters).filter(|&a| l.eval(a)).collect(),
                None => {
                    if ei as u32 >= letters {
                        return Err(Error::HoaParse {
                            line: 1,
                            msg: format!("state {h}: more implicit-label edges than letters"),
                        });
                    }
                    vec![ei as u32]
                }
            };
            for a in matches {
                let slot = (h << k) | a as usize;
                if table[slot] != NONE {
                    return Err(Error::NotDeterministic {
                        detail: format!(
                            "state {h} has two edges for letter {}",
                            letter_name(&aps, a)
                        ),
                    });
                }
                table[slot] = e.dst as u32;
                edge_acc[slot] = e.acc;
            }
        }
    }
    // Complete with a rejecting sink where needed.
    if table.contains(&NONE) {
        let sink = n as u32;
        table.extend(std::iter::repeat_n(sink, letters as usize));
        edge_acc.extend(std::iter::repeat_n(false, letters as usize));
        state_acc.push(false);
        for t in table.iter_mut() {
            if *t == NONE {
                *t = sink;
            }
        }
    }
    if !any_edge_marks {
        return Dba::new(aps, start as u32, state_acc, table);
    }
    // Transition-based marks: states (h, b) where b says the edge just taken was accepting.
    // A state-based mark on h counts as a mark on every edge leaving h.
    let mut id: HashMap<(u32, bool), u32> = HashMap::new();
    let mut queue: Vec<(u32, bool)> = vec![(start as u32, false)];
    id.insert((start as u32, false), 0);
    let mut new_table: Vec<u32> = Vec::new();
    let mut new_acc: Vec<bool> = Vec::new();
    let mut qi = 0;
    while qi < queue.len() {
        let (h, b) = queue[qi];
        qi += 1;
        new_acc.push(b);
        for a in 0..letters {
            let slot = ((h as usize) << k) | a as usize;
            let key = (table[slot], edge_acc[slot] || state_acc[h as usize]);
            let next = match id.get(&key) {
                Some(&v) => v,
                None => {
                    let v = queue.len() as u32;
                    id.insert(key, v);
                    queue.push(key);
                    v
                }
            };
            new_table.push(next);
        }
    }
    Dba::new(aps, 0, new_acc, new_table)
}

fn letter_name(aps: &[String], a: u32) -> String {
    if aps.is_empty() {
        return "{}".into();
    }
    let parts: Vec<String> = aps
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if (a >> i) & 1 == 1 {
                p.clone()
            } else {
                format!("!{p}")
            }
        })
        .collect();
    parts.join("&")
}

#[cfg(test)]
mod tests {
    use super::*;

    const GFA: &str = r#"HOA: v1
name: "G F a"
States: 2
Start: 0
AP: 1 "a"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc complete deterministic
--BODY--
State: 0
[!0] 0
[0] 1
State: 1 {0}
[!0] 0
[0] 1
--END--
"#;

    #[test]
    fn parses_state_based() {
        let d = parse(GFA).unwrap();
        assert_eq!(d.num_states(), 2);
        assert_eq!(d.step(0, 1), 1);
        assert_eq!(d.step(1, 0), 0);
        assert!(d.is_accepting(1) && !d.is_accepting(0));
    }

    #[test]
    fn transition_based_is_converted() {
        let t = "HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0] 0 {0}\n[!0] 0\n--END--\n";
        let d = parse(t).unwrap();
        // Reading a leads to an accepting state, reading !a to a rejecting one.
        let h = d.step(d.initial, 1);
        assert!(d.is_accepting(h));
        assert!(!d.is_accepting(d.step(h, 0)));
    }

    #[test]
    fn incomplete_gets_sink() {
        let t = "HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n[0] 0\n--END--\n";
        let d = parse(t).unwrap();
        assert_eq!(d.num_states(), 2);
        assert!(!d.is_accepting(d.step(0, 0)));
    }

    #[test]
    fn rejects_nondeterminism_and_other_acceptance() {
        let nd = "HOA: v1\nStates: 2\nStart: 0\nAP: 1 \"a\"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0] 0\n[t] 1\nState: 1 {0}\n[t] 1\n--END--\n";
        assert!(matches!(parse(nd), Err(Error::NotDeterministic { .. })));
        let co = GFA.replace("Acceptance: 1 Inf(0)", "Acceptance: 1 Fin(0)");
        assert!(matches!(parse(&co), Err(Error::NotBuchi { .. })));
        assert!(matches!(
            parse("HOA: v1\nStates: 1\n--BODY--\n"),
            Err(Error::HoaParse { .. })
        ));
    }
}
