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
//!
//! `States:`, `AP:` and `Acceptance:` may each appear once (as in the HOA format and Spot's
//! reader); a repeated one is an error rather than a silent override or, for `AP:`, a
//! concatenation.
//!
//! The reader runs in stages, one function each: `tokenize` (tokens with their 1-based line),
//! `parse_header`, `check_header` (acceptance, initial state, alphabet), `parse_body` (state
//! and edge lines), `check_numbering` (ids against `States:`, table size), `build_table` (edge
//! labels to letters, determinism), `complete` (the rejecting sink) and `to_state_based`.
//! Every error names the line of the offending token: in [`Error::HoaParse`]'s `line`, or in
//! the text of [`Error::NotDeterministic`] and [`Error::BudgetExceeded`], which have no line
//! field. [`Error::NotBuchi`] carries the condition as written; a document has one
//! `Acceptance:` line.

use super::dba::{Dba, MAX_APS};
use crate::error::{Error, Result};
use std::collections::HashMap;
use std::rc::Rc;

/// Largest transition table (states × letters) the reader allocates: about 1.3 GB with the
/// acceptance flags. A `States:` header or a state id beyond it is an error, not an abort.
const MAX_TABLE_ENTRIES: usize = 1 << 28;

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

/// A token and the 1-based line where it starts.
#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    line: usize,
}

fn parse_error<T>(line: usize, msg: impl Into<String>) -> Result<T> {
    Err(Error::HoaParse {
        line,
        msg: msg.into(),
    })
}

// ---------------------------------------------------------------------------------------------
// Tokens

/// Splits the text into tokens, counting lines (also inside comments and strings).
struct Lexer {
    chars: Vec<char>,
    i: usize,
    line: usize,
    out: Vec<Token>,
}

/// The tokens of `text`, each with its line.
fn tokenize(text: &str) -> Result<Vec<Token>> {
    let mut lx = Lexer {
        chars: text.chars().collect(),
        i: 0,
        line: 1,
        out: Vec::new(),
    };
    while let Some(&c) = lx.chars.get(lx.i) {
        lx.token(c)?;
    }
    Ok(lx.out)
}

fn is_word_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_' || c == '-'
}

impl Lexer {
    /// Consume one token (or blank, or comment) starting with `c`.
    fn token(&mut self, c: char) -> Result<()> {
        match c {
            '\n' => {
                self.line += 1;
                self.i += 1;
            }
            c if c.is_whitespace() => self.i += 1,
            '/' if self.at("/*") => self.comment(),
            '"' => self.string()?,
            c if c.is_ascii_digit() => self.number(),
            '-' => self.marker()?,
            '@' => {
                self.i += 1;
                let s = self.word();
                self.push(Tok::Alias(s));
            }
            c if c.is_alphabetic() || c == '_' => {
                let s = self.word();
                if self.chars.get(self.i) == Some(&':') {
                    self.i += 1;
                    self.push(Tok::Header(s));
                } else {
                    self.push(Tok::Ident(s));
                }
            }
            c if "[]{}()!&|".contains(c) => {
                self.i += 1;
                self.push(Tok::Punct(c));
            }
            _ => return parse_error(self.line, format!("unexpected character '{c}'")),
        }
        Ok(())
    }

    fn push(&mut self, tok: Tok) {
        self.out.push(Token {
            tok,
            line: self.line,
        });
    }

    fn at(&self, pat: &str) -> bool {
        pat.chars()
            .enumerate()
            .all(|(j, p)| self.chars.get(self.i + j) == Some(&p))
    }

    /// A `/* ... */` comment; an unterminated one runs to the end of the text.
    fn comment(&mut self) {
        self.i += 2;
        while self.i + 1 < self.chars.len() && !self.at("*/") {
            if self.chars[self.i] == '\n' {
                self.line += 1;
            }
            self.i += 1;
        }
        self.i += 2;
    }

    /// A double-quoted string with `\` escapes; its token has the line where it starts.
    fn string(&mut self) -> Result<()> {
        let start = self.line;
        let mut s = String::new();
        self.i += 1;
        loop {
            let c = match self.chars.get(self.i) {
                None => return parse_error(start, "unterminated string"),
                Some('"') => break,
                Some('\\') => {
                    self.i += 1;
                    match self.chars.get(self.i) {
                        Some(&n) => n,
                        None => continue,
                    }
                }
                Some(&c) => c,
            };
            if c == '\n' {
                self.line += 1;
            }
            s.push(c);
            self.i += 1;
        }
        self.i += 1;
        self.out.push(Token {
            tok: Tok::Str(s),
            line: start,
        });
        Ok(())
    }

    /// A decimal integer (saturating: a huge id is rejected later, by value).
    fn number(&mut self) {
        let mut v: u64 = 0;
        while let Some(d) = self.chars.get(self.i).and_then(|c| c.to_digit(10)) {
            v = v.saturating_mul(10).saturating_add(d as u64);
            self.i += 1;
        }
        self.push(Tok::Int(v));
    }

    /// `--BODY--`, `--END--` or `--ABORT--`.
    fn marker(&mut self) -> Result<()> {
        for (pat, tok) in [
            ("--BODY--", Tok::Body),
            ("--END--", Tok::End),
            ("--ABORT--", Tok::Abort),
        ] {
            if self.at(pat) {
                self.push(tok);
                self.i += pat.len();
                return Ok(());
            }
        }
        parse_error(self.line, "unexpected character '-'")
    }

    /// Letters, digits, `_` and `-` from the current position.
    fn word(&mut self) -> String {
        let mut s = String::new();
        while let Some(&c) = self.chars.get(self.i).filter(|&&c| is_word_char(c)) {
            s.push(c);
            self.i += 1;
        }
        s
    }
}

// ---------------------------------------------------------------------------------------------
// Labels and the token cursor

/// Deepest nesting of `!`, `(` and aliases in one label. Real automata nest a few levels; the
/// bound keeps the recursive parser, evaluation and drop within the stack whatever the input,
/// also in a debug build on a 2 MiB thread stack (the test harness's; 1000 levels overflowed
/// it there).
const MAX_LABEL_DEPTH: usize = 200;

/// Most label-node evaluations that [`build_table`] may do (the sum over edges of the label
/// size times the number of letters): about a second. Aliases are shared, not copied, so a
/// label's size can grow exponentially with the aliases it uses while its text stays short.
const MAX_LABEL_WORK: u64 = 1 << 28;

/// An edge or state label. Conjunctions and disjunctions are flat (a long chain adds no
/// depth), and aliases are shared.
#[derive(Debug)]
enum Label {
    True,
    False,
    Ap(usize),
    Not(Rc<Label>),
    And(Vec<Rc<Label>>),
    Or(Vec<Rc<Label>>),
}

impl Label {
    fn eval(&self, letter: u32) -> bool {
        match self {
            Label::True => true,
            Label::False => false,
            Label::Ap(i) => (letter >> i) & 1 == 1,
            Label::Not(a) => !a.eval(letter),
            Label::And(v) => v.iter().all(|l| l.eval(letter)),
            Label::Or(v) => v.iter().any(|l| l.eval(letter)),
        }
    }
}

/// A label with its depth (at most [`MAX_LABEL_DEPTH`]) and its size: the nodes one
/// evaluation visits, counting a shared alias at every use (saturating).
#[derive(Clone, Debug)]
struct Labeled {
    label: Rc<Label>,
    depth: usize,
    size: u64,
}

impl Labeled {
    fn leaf(label: Label) -> Labeled {
        Labeled {
            label: Rc::new(label),
            depth: 1,
            size: 1,
        }
    }
}

/// A cursor over the tokens, with what the header declared that labels need.
struct Parser {
    toks: Vec<Token>,
    pos: usize,
    num_aps: usize,
    aliases: HashMap<String, Labeled>,
    /// `!` and `(` open around the cursor (bounded by [`MAX_LABEL_DEPTH`]).
    nesting: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.tok)
    }

    /// Line of the token at the cursor (of the last token at the end of the input).
    fn line(&self) -> usize {
        self.toks
            .get(self.pos)
            .or(self.toks.last())
            .map_or(1, |t| t.line)
    }

    /// An error at the token under the cursor.
    fn err<T>(&self, msg: impl Into<String>) -> Result<T> {
        parse_error(self.line(), msg)
    }

    /// The next token and its line.
    fn next(&mut self) -> Option<(Tok, usize)> {
        let t = self.toks.get(self.pos).map(|t| (t.tok.clone(), t.line));
        self.pos += 1;
        t
    }

    /// An error at the token just read, which was not the `expected` one.
    fn unexpected<T>(&mut self, expected: &str) -> Result<T> {
        self.pos -= 1;
        let found = describe(self.peek());
        self.err(format!("expected {expected}, found {found}"))
    }

    fn expect_punct(&mut self, c: char) -> Result<()> {
        match self.next() {
            Some((Tok::Punct(p), _)) if p == c => Ok(()),
            _ => self.unexpected(&format!("'{c}'")),
        }
    }

    /// An integer and its line.
    fn int(&mut self, what: &str) -> Result<(u64, usize)> {
        match self.next() {
            Some((Tok::Int(v), line)) => Ok((v, line)),
            _ => self.unexpected(&format!("{what} (an integer)")),
        }
    }

    /// `[label]` if the cursor is on `[`.
    fn bracketed_label(&mut self) -> Result<Option<Labeled>> {
        if self.peek() != Some(&Tok::Punct('[')) {
            return Ok(None);
        }
        self.pos += 1;
        let l = self.label_or()?;
        self.expect_punct(']')?;
        Ok(Some(l))
    }

    /// The node `op(parts)` (or the one part), if it is not nested too deeply.
    fn node(
        &self,
        line: usize,
        mut parts: Vec<Labeled>,
        op: fn(Vec<Rc<Label>>) -> Label,
    ) -> Result<Labeled> {
        if parts.len() == 1 {
            return Ok(parts.remove(0));
        }
        let depth = 1 + parts.iter().map(|l| l.depth).max().unwrap_or(0);
        if depth > MAX_LABEL_DEPTH {
            return parse_error(
                line,
                format!("label nested more than {MAX_LABEL_DEPTH} levels deep"),
            );
        }
        let size = parts.iter().fold(1u64, |a, l| a.saturating_add(l.size));
        Ok(Labeled {
            label: Rc::new(op(parts.into_iter().map(|l| l.label).collect())),
            depth,
            size,
        })
    }

    fn label_or(&mut self) -> Result<Labeled> {
        let line = self.line();
        let mut parts = vec![self.label_and()?];
        while self.peek() == Some(&Tok::Punct('|')) {
            self.pos += 1;
            parts.push(self.label_and()?);
        }
        self.node(line, parts, Label::Or)
    }

    fn label_and(&mut self) -> Result<Labeled> {
        let line = self.line();
        let mut parts = vec![self.label_not()?];
        while self.peek() == Some(&Tok::Punct('&')) {
            self.pos += 1;
            parts.push(self.label_not()?);
        }
        self.node(line, parts, Label::And)
    }

    /// `!` or `(` at `line`: the label inside, one level deeper.
    fn nested(&mut self, line: usize, negated: bool) -> Result<Labeled> {
        if self.nesting >= MAX_LABEL_DEPTH {
            return parse_error(
                line,
                format!("label nested more than {MAX_LABEL_DEPTH} levels deep"),
            );
        }
        self.nesting += 1;
        let inner = if negated {
            self.label_not()
        } else {
            self.label_or()
                .and_then(|l| self.expect_punct(')').map(|()| l))
        };
        self.nesting -= 1;
        let l = inner?;
        if !negated {
            return Ok(l);
        }
        if l.depth >= MAX_LABEL_DEPTH {
            return parse_error(
                line,
                format!("label nested more than {MAX_LABEL_DEPTH} levels deep"),
            );
        }
        Ok(Labeled {
            label: Rc::new(Label::Not(l.label)),
            depth: l.depth + 1,
            size: l.size.saturating_add(1),
        })
    }

    fn label_not(&mut self) -> Result<Labeled> {
        match self.next() {
            Some((Tok::Punct('!'), line)) => self.nested(line, true),
            Some((Tok::Punct('('), line)) => self.nested(line, false),
            Some((Tok::Ident(s), _)) if s == "t" => Ok(Labeled::leaf(Label::True)),
            Some((Tok::Ident(s), _)) if s == "f" => Ok(Labeled::leaf(Label::False)),
            Some((Tok::Int(v), line)) if v as usize >= self.num_aps => parse_error(
                line,
                format!(
                    "label uses proposition {v}, but only {} are declared",
                    self.num_aps
                ),
            ),
            Some((Tok::Int(v), _)) => Ok(Labeled::leaf(Label::Ap(v as usize))),
            Some((Tok::Alias(a), line)) => match self.aliases.get(&a) {
                Some(l) => Ok(l.clone()),
                None => parse_error(line, format!("unknown alias @{a}")),
            },
            _ => self.unexpected("a label"),
        }
    }

    /// `{0 1 ...}` if the cursor is on `{`: does it hold acceptance set 0?
    fn acc_marks(&mut self) -> Result<bool> {
        let mut has_zero = false;
        if self.peek() == Some(&Tok::Punct('{')) {
            self.pos += 1;
            loop {
                match self.next() {
                    Some((Tok::Punct('}'), _)) => break,
                    Some((Tok::Int(x), _)) => has_zero |= x == 0,
                    _ => return self.unexpected("an acceptance set number or '}'"),
                }
            }
        }
        Ok(has_zero)
    }
}

/// `s` in double quotes with control characters escaped (a message stays one line), cut
/// after 40 characters.
fn quoted(s: &str) -> String {
    let mut q: String = s
        .chars()
        .take(40)
        .collect::<String>()
        .escape_debug()
        .to_string();
    if s.chars().count() > 40 {
        q.push_str("...");
    }
    format!("\"{q}\"")
}

fn describe(t: Option<&Tok>) -> String {
    match t {
        None => "end of input".into(),
        Some(Tok::Header(h)) => format!("header '{h}:'"),
        Some(Tok::Str(s)) => format!("string {}", quoted(s)),
        Some(Tok::Int(v)) => format!("{v}"),
        Some(Tok::Ident(s)) => format!("'{s}'"),
        Some(Tok::Alias(s)) => format!("@{s}"),
        Some(Tok::Punct(c)) => format!("'{c}'"),
        Some(Tok::Body) => "--BODY--".into(),
        Some(Tok::End) => "--END--".into(),
        Some(Tok::Abort) => "--ABORT--".into(),
    }
}

// ---------------------------------------------------------------------------------------------
// Header

/// What the header declares, with the lines needed for later errors.
#[derive(Default)]
struct Header {
    /// `States:` and its line.
    num_states: Option<(u64, usize)>,
    /// Every `Start:` state and its line.
    starts: Vec<(u64, usize)>,
    aps: Vec<String>,
    /// Line of `AP:`.
    aps_line: Option<usize>,
    /// `Acceptance:` as (number of sets, condition without blanks, line).
    acceptance: Option<(u64, String, usize)>,
    /// Line of `--BODY--`.
    body_line: usize,
}

/// `HOA: v1` and the header items up to `--BODY--`.
fn parse_header(p: &mut Parser) -> Result<Header> {
    match p.next() {
        Some((Tok::Header(h), _)) if h == "HOA" => {}
        _ => {
            p.pos = 0;
            return p.err("a HOA document starts with 'HOA: v1'");
        }
    }
    // The version is not checked.
    p.next();
    let mut h = Header::default();
    loop {
        match p.next() {
            Some((Tok::Body, line)) => {
                h.body_line = line;
                return Ok(h);
            }
            Some((Tok::Header(name), line)) => header_item(p, &name, line, &mut h)?,
            Some((Tok::Abort, line)) => {
                return parse_error(line, "the document was aborted (--ABORT--)")
            }
            _ => return p.unexpected("a header or --BODY--"),
        }
    }
}

/// The values of the header item `name:` found on `line`.
fn header_item(p: &mut Parser, name: &str, line: usize, h: &mut Header) -> Result<()> {
    let first = match name {
        "States" => h.num_states.map(|s| s.1),
        "AP" => h.aps_line,
        "Acceptance" => h.acceptance.as_ref().map(|a| a.2),
        _ => None,
    };
    if let Some(first) = first {
        return parse_error(
            line,
            format!("'{name}:' given twice (first on line {first})"),
        );
    }
    match name {
        "States" => h.num_states = Some(p.int("the number of states")?),
        "Start" => {
            h.starts.push(p.int("an initial state")?);
            if p.peek() == Some(&Tok::Punct('&')) {
                return Err(Error::NotDeterministic {
                    detail: format!(
                        "universal initial state on line {line} (alternating automaton)"
                    ),
                });
            }
        }
        "AP" => {
            h.aps = propositions(p)?;
            h.aps_line = Some(line);
            p.num_aps = h.aps.len();
        }
        "Alias" => {
            let alias = match p.next() {
                Some((Tok::Alias(a), _)) => a,
                _ => {
                    p.pos -= 1;
                    return p.err("expected an alias name after 'Alias:'");
                }
            };
            let l = p.label_or()?;
            p.aliases.insert(alias, l);
        }
        "Acceptance" => {
            let (n, cond) = acceptance(p)?;
            h.acceptance = Some((n, cond, line));
        }
        _ => {
            // Other headers (name, tool, properties, acc-name...) carry nothing we need.
            while !matches!(p.peek(), None | Some(Tok::Header(_) | Tok::Body)) {
                p.pos += 1;
            }
        }
    }
    Ok(())
}

/// `AP: n "p0" ... "p(n-1)"`.
fn propositions(p: &mut Parser) -> Result<Vec<String>> {
    let (n, _) = p.int("the number of propositions")?;
    let mut aps = Vec::new();
    for _ in 0..n {
        match p.next() {
            // A name is printed in messages and exports: one line.
            Some((Tok::Str(s), line)) if s.chars().any(char::is_control) => {
                return parse_error(
                    line,
                    format!(
                        "proposition name {} contains a control character",
                        quoted(&s)
                    ),
                )
            }
            Some((Tok::Str(s), _)) => aps.push(s),
            _ => return p.unexpected("a proposition name"),
        }
    }
    Ok(aps)
}

/// `Acceptance: n cond`, the condition with its blanks removed (`Inf(0)`).
fn acceptance(p: &mut Parser) -> Result<(u64, String)> {
    let (n, _) = p.int("the number of acceptance sets")?;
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
    Ok((n, cond))
}

/// What the body needs from a checked header.
struct Checked {
    /// Every state is accepting (`Acceptance: 0 t`).
    all_accepting: bool,
    /// The initial state and the line of `Start:`.
    start: (u64, usize),
}

/// The acceptance is Büchi (or `t`, `f`), there is one initial state, the alphabet fits.
fn check_header(h: &Header) -> Result<Checked> {
    let all_accepting = match &h.acceptance {
        None => return parse_error(h.body_line, "missing 'Acceptance:' header before --BODY--"),
        Some((1, c, _)) if c == "Inf(0)" => false,
        Some((0, c, _)) if c == "t" => true,
        Some((0, c, _)) if c == "f" => false,
        Some((n, c, _)) => {
            return Err(Error::NotBuchi {
                acceptance: format!("{n} {c}"),
            })
        }
    };
    if h.starts.len() > 1 {
        let lines: Vec<String> = h.starts.iter().map(|s| s.1.to_string()).collect();
        return Err(Error::NotDeterministic {
            detail: format!(
                "{} initial states (lines {})",
                h.starts.len(),
                lines.join(", ")
            ),
        });
    }
    let Some(&start) = h.starts.first() else {
        return parse_error(
            h.body_line,
            "missing 'Start:' header before --BODY-- (no initial state)",
        );
    };
    if h.aps.len() > MAX_APS {
        return Err(Error::BudgetExceeded {
            what: format!(
                "automaton alphabet ({} propositions, line {})",
                h.aps.len(),
                h.aps_line.unwrap_or(1)
            ),
            limit: MAX_APS as u64,
        });
    }
    Ok(Checked {
        all_accepting,
        start,
    })
}

// ---------------------------------------------------------------------------------------------
// Body

struct Edge {
    /// `None`: an implicit label (the i-th edge reads letter i).
    label: Option<Labeled>,
    dst: u64,
    acc: bool,
    line: usize,
}

struct StateDecl {
    id: u64,
    /// Line of `State:`.
    line: usize,
    acc: bool,
    edges: Vec<Edge>,
}

/// The `State:` blocks up to `--END--`.
fn parse_body(p: &mut Parser) -> Result<Vec<StateDecl>> {
    let mut states: Vec<StateDecl> = Vec::new();
    // Line of the declaration of every state id seen so far.
    let mut declared: HashMap<u64, usize> = HashMap::new();
    loop {
        match p.next() {
            Some((Tok::End, _)) => return Ok(states),
            Some((Tok::Header(h), line)) if h == "State" => {
                let s = parse_state(p, line, &declared)?;
                declared.insert(s.id, line);
                states.push(s);
            }
            _ => return p.unexpected("'State:' or --END--"),
        }
    }
}

/// `State: [label] id "name" {marks}` (read from after `State:`, on `line`) and its edges;
/// `declared` gives the line of every state declared before.
fn parse_state(p: &mut Parser, line: usize, declared: &HashMap<u64, usize>) -> Result<StateDecl> {
    let state_label = p.bracketed_label()?;
    let (id, _) = p.int("a state number")?;
    if let Some(first) = declared.get(&id) {
        return parse_error(
            line,
            format!("state {id} is declared twice (first on line {first})"),
        );
    }
    if let Some(Tok::Str(_)) = p.peek() {
        p.pos += 1;
    }
    let acc = p.acc_marks()?;
    let mut edges = Vec::new();
    while !matches!(p.peek(), None | Some(Tok::Header(_) | Tok::End)) {
        edges.push(parse_edge(p, id, &state_label)?);
    }
    Ok(StateDecl {
        id,
        line,
        acc,
        edges,
    })
}

/// `[label] dst {marks}`; without a label the state label, if any, applies.
fn parse_edge(p: &mut Parser, state: u64, state_label: &Option<Labeled>) -> Result<Edge> {
    let line = p.line();
    let label = match p.bracketed_label()? {
        Some(l) => Some(l),
        None => state_label.clone(),
    };
    let (dst, _) = p.int("a target state")?;
    if p.peek() == Some(&Tok::Punct('&')) {
        return Err(Error::NotDeterministic {
            detail: format!(
                "state {state} has a universal edge on line {line} (alternating automaton)"
            ),
        });
    }
    let acc = p.acc_marks()?;
    Ok(Edge {
        label,
        dst,
        acc,
        line,
    })
}

// ---------------------------------------------------------------------------------------------
// Numbering, transition table, completion

/// The ids are below `States:` (when given) and the initial state exists; the number of rows
/// of the table: dense ids are the HOA numbers, and a state referenced but not declared has
/// no edges.
fn check_numbering(h: &Header, c: &Checked, states: &[StateDecl]) -> Result<usize> {
    if let Some((ns, _)) = h.num_states {
        if let Some(s) = states.iter().find(|s| s.id >= ns) {
            return parse_error(s.line, format!("state {} is not below States: {ns}", s.id));
        }
    }
    let max_declared = states
        .iter()
        .map(|s| s.id.saturating_add(1))
        .max()
        .unwrap_or(0);
    let n_decl = match h.num_states {
        Some((ns, _)) => ns.max(states.len() as u64),
        None => max_declared,
    };
    let (start, start_line) = c.start;
    if start >= n_decl.max(1) {
        return parse_error(start_line, format!("initial state {start} does not exist"));
    }
    let edges = states.iter().flat_map(|s| s.edges.iter());
    if let Some((ns, _)) = h.num_states {
        if let Some(e) = edges.clone().find(|e| e.dst >= ns) {
            return parse_error(
                e.line,
                format!("an edge goes to state {}, not below States: {ns}", e.dst),
            );
        }
    }
    // The largest id, and the line that names it (for the size check).
    let mut extent = (
        n_decl.saturating_sub(1),
        h.num_states.map_or(h.body_line, |s| s.1),
    );
    let ids = states.iter().map(|s| (s.id, s.line));
    for (id, line) in ids.chain(edges.map(|e| (e.dst, e.line))) {
        if id > extent.0 {
            extent = (id, line);
        }
    }
    let letters = 1u64 << h.aps.len();
    let (max_id, line) = extent;
    if max_id >= u32::MAX as u64 - 1 || (max_id + 2) * letters > MAX_TABLE_ENTRIES as u64 {
        return Err(Error::BudgetExceeded {
            what: format!(
                "automaton transition table (state {max_id} on line {line}, {letters} letters)"
            ),
            limit: MAX_TABLE_ENTRIES as u64,
        });
    }
    Ok(max_id as usize + 1)
}

/// Marks a letter without a transition until [`complete`].
const NONE: u32 = u32::MAX;

/// The transition function as a full table over letters (`next[(h << k) | letter]`), with
/// the acceptance of every edge and state.
struct Table {
    k: usize,
    next: Vec<u32>,
    edge_acc: Vec<bool>,
    state_acc: Vec<bool>,
    any_edge_marks: bool,
}

/// Evaluate every edge label on every letter; two edges of a state for one letter are an
/// error. O(|edges| · 2^k).
fn build_table(aps: &[String], states: &[StateDecl], n: usize, all: bool) -> Result<Table> {
    let k = aps.len();
    check_label_work(states, k)?;
    let mut t = Table {
        k,
        next: vec![NONE; n << k],
        edge_acc: vec![false; n << k],
        state_acc: vec![all; n],
        any_edge_marks: false,
    };
    for s in states {
        let h = s.id as usize;
        t.state_acc[h] |= s.acc;
        for (i, e) in s.edges.iter().enumerate() {
            t.any_edge_marks |= e.acc;
            for a in edge_letters(e, i, k, h)? {
                let slot = (h << k) | a as usize;
                if t.next[slot] != NONE {
                    return Err(two_edges(s, i, a, aps));
                }
                t.next[slot] = e.dst as u32;
                t.edge_acc[slot] = e.acc;
            }
        }
    }
    Ok(t)
}

/// The evaluations [`build_table`] will do are within [`MAX_LABEL_WORK`]; the error names the
/// line of the edge that crosses it.
fn check_label_work(states: &[StateDecl], k: usize) -> Result<()> {
    let letters = 1u64 << k;
    let mut work: u64 = 0;
    for e in states.iter().flat_map(|s| s.edges.iter()) {
        let size = e.label.as_ref().map_or(0, |l| l.size);
        work = work.saturating_add(size.saturating_mul(letters));
        if work > MAX_LABEL_WORK {
            return Err(Error::BudgetExceeded {
                what: format!(
                    "automaton labels (label evaluations up to the edge on line {}, {letters} \
                     letters)",
                    e.line
                ),
                limit: MAX_LABEL_WORK,
            });
        }
    }
    Ok(())
}

/// The letters edge number `index` of state `h` reads.
fn edge_letters(e: &Edge, index: usize, k: usize, h: usize) -> Result<Vec<u32>> {
    let letters = 1u32 << k;
    match &e.label {
        Some(l) => Ok((0..letters).filter(|&a| l.label.eval(a)).collect()),
        None if index < letters as usize => Ok(vec![index as u32]),
        None => parse_error(
            e.line,
            format!("state {h}: more implicit-label edges than letters"),
        ),
    }
}

/// The error for edge `index` of `s` reading letter `a` that an earlier edge reads too.
fn two_edges(s: &StateDecl, index: usize, a: u32, aps: &[String]) -> Error {
    let k = aps.len();
    let first = s.edges[..index]
        .iter()
        .enumerate()
        .find(|(j, e)| edge_letters(e, *j, k, 0).is_ok_and(|ls| ls.contains(&a)))
        .map_or(s.line, |(_, e)| e.line);
    Error::NotDeterministic {
        detail: format!(
            "state {} has two edges for letter {} (lines {first} and {})",
            s.id,
            letter_name(aps, a),
            s.edges[index].line
        ),
    }
}

/// Send the missing letters to a new rejecting sink, if any letter is missing.
fn complete(t: &mut Table) {
    if !t.next.contains(&NONE) {
        return;
    }
    let sink = t.state_acc.len() as u32;
    let letters = 1usize << t.k;
    t.next.extend(std::iter::repeat_n(sink, letters));
    t.edge_acc.extend(std::iter::repeat_n(false, letters));
    t.state_acc.push(false);
    for x in t.next.iter_mut().filter(|x| **x == NONE) {
        *x = sink;
    }
}

/// Transition-based marks: states (h, b) where b says the edge just taken was accepting; a
/// state-based mark on h counts as a mark on every edge leaving h. Only the pairs reachable
/// from (start, false) are built, at most twice the states.
fn to_state_based(aps: Vec<String>, start: u32, t: &Table) -> Result<Dba> {
    let k = t.k;
    let mut id: HashMap<(u32, bool), u32> = HashMap::new();
    let mut queue: Vec<(u32, bool)> = vec![(start, false)];
    id.insert((start, false), 0);
    let mut next: Vec<u32> = Vec::new();
    let mut acc: Vec<bool> = Vec::new();
    let mut qi = 0;
    while qi < queue.len() {
        let (h, b) = queue[qi];
        qi += 1;
        acc.push(b);
        for a in 0..1usize << k {
            let slot = ((h as usize) << k) | a;
            let key = (t.next[slot], t.edge_acc[slot] || t.state_acc[h as usize]);
            let v = *id.entry(key).or_insert_with(|| {
                queue.push(key);
                queue.len() as u32 - 1
            });
            next.push(v);
        }
    }
    Dba::new(aps, 0, acc, next)
}

/// Parse a HOA document into a complete, state-based [`Dba`] (see the module docs).
pub fn parse(text: &str) -> Result<Dba> {
    let mut p = Parser {
        toks: tokenize(text)?,
        pos: 0,
        num_aps: 0,
        aliases: HashMap::new(),
        nesting: 0,
    };
    let header = parse_header(&mut p)?;
    let checked = check_header(&header)?;
    let states = parse_body(&mut p)?;
    let n = check_numbering(&header, &checked, &states)?;
    let mut table = build_table(&header.aps, &states, n, checked.all_accepting)?;
    complete(&mut table);
    let start = checked.start.0 as u32;
    if table.any_edge_marks {
        to_state_based(header.aps, start, &table)
    } else {
        Dba::new(header.aps, start, table.state_acc, table.next)
    }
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

    /// A small valid document, one item per line (line numbers in the comments).
    const BASE: [&str; 12] = [
        "HOA: v1",              // 1
        "States: 2",            // 2
        "Start: 0",             // 3
        "AP: 1 \"a\"",          // 4
        "Acceptance: 1 Inf(0)", // 5
        "--BODY--",             // 6
        "State: 0",             // 7
        "[0] 1",                // 8
        "[!0] 0",               // 9
        "State: 1 {0}",         // 10
        "[t] 1",                // 11
        "--END--",              // 12
    ];

    /// `BASE` with line `line` (1-based) replaced by `text` (which may span lines).
    fn with_line(line: usize, text: &str) -> String {
        let mut v: Vec<&str> = BASE.to_vec();
        v[line - 1] = text;
        v.join("\n") + "\n"
    }

    /// The line of the `HoaParse` error that `text` gives.
    fn error_line(text: &str) -> usize {
        match parse(text) {
            Err(Error::HoaParse { line, .. }) => line,
            other => panic!("expected a HOA syntax error, got {other:?}"),
        }
    }

    /// The text of the `NotDeterministic` error that `text` gives.
    fn nondeterminism(text: &str) -> String {
        match parse(text) {
            Err(Error::NotDeterministic { detail }) => detail,
            other => panic!("expected a determinism error, got {other:?}"),
        }
    }

    #[test]
    fn base_document_parses() {
        let d = parse(&BASE.join("\n")).unwrap();
        assert_eq!(d.num_states(), 2);
    }

    #[test]
    fn tokenizer_errors_name_their_line() {
        // The string opens on line 4 and never closes.
        assert_eq!(error_line(&with_line(4, "AP: 1 \"a")), 4);
        assert_eq!(error_line(&with_line(8, "[0] 1 $")), 8);
        assert_eq!(error_line(&with_line(9, "-- [!0] 0")), 9);
        // Lines inside comments and strings count.
        let t = with_line(2, "/* one\ntwo */ name: \"x\ny\"\nStates: 2");
        assert_eq!(error_line(&t.replace("[!0] 0", "[!0] 0 %")), 12);
    }

    #[test]
    fn header_errors_name_their_line() {
        assert_eq!(
            error_line(&format!("\n\nStates: 1\n{}", BASE.join("\n"))),
            3
        );
        assert_eq!(error_line(&with_line(5, "--ABORT--")), 5);
        assert_eq!(error_line(&with_line(3, "Start: 0 7")), 3);
        assert_eq!(error_line(&with_line(2, "States: x")), 2);
        assert_eq!(error_line(&with_line(4, "AP: 2 \"a\"\nfoo: 1")), 5);
        assert_eq!(
            error_line(&with_line(5, "Alias:\n7\nAcceptance: 1 Inf(0)")),
            6
        );
        assert_eq!(error_line(&with_line(5, "Acceptance: 1\n\"Inf\"")), 6);
        assert_eq!(error_line(&with_line(5, "Acceptance: 1 Inf(0)\nAP: 0")), 6);
        assert_eq!(error_line(&with_line(2, "States: 2\nStates: 2")), 3);
        assert_eq!(error_line(&with_line(5, "acc-name: Buchi")), 6);
        assert_eq!(error_line(&with_line(3, "")), 6);
    }

    #[test]
    fn header_errors_without_a_line_field_say_the_line() {
        assert!(nondeterminism(&with_line(3, "Start: 0 & 1")).contains("on line 3"));
        let two = nondeterminism(&with_line(3, "Start: 0\nStart: 1"));
        assert!(two.contains("2 initial states (lines 3, 4)"), "{two}");
        let names: Vec<String> = (0..=MAX_APS).map(|i| format!("\"p{i}\"")).collect();
        let aps = format!("AP: {} {}", MAX_APS + 1, names.join(" "));
        match parse(&with_line(4, &aps)) {
            Err(Error::BudgetExceeded { what, .. }) => assert!(what.contains("line 4"), "{what}"),
            other => panic!("{other:?}"),
        }
        // NotBuchi carries the condition as written; the document has one Acceptance line.
        assert!(matches!(
            parse(&with_line(5, "Acceptance: 1 Fin(0)")),
            Err(Error::NotBuchi { acceptance }) if acceptance == "1 Fin(0)"
        ));
    }

    #[test]
    fn label_errors_name_their_line() {
        assert_eq!(error_line(&with_line(8, "[1] 1")), 8);
        assert_eq!(error_line(&with_line(8, "[@b] 1")), 8);
        assert_eq!(error_line(&with_line(8, "[0 &\n] 1")), 9);
        assert_eq!(error_line(&with_line(8, "[0 1")), 8);
        assert_eq!(error_line(&with_line(8, "[(0] 1")), 8);
        assert_eq!(error_line(&with_line(10, "State: 1 {0 a}")), 10);
    }

    #[test]
    fn body_errors_name_their_line() {
        assert_eq!(error_line(&with_line(10, "Stat: 1")), 10);
        assert_eq!(error_line(&with_line(10, "State: x")), 10);
        assert_eq!(error_line(&with_line(9, "[!0]")), 10);
        // The repeated declaration is on line 10, the state line after it on 11.
        assert_eq!(error_line(&with_line(10, "State: 0")), 10);
        let d = nondeterminism(&with_line(9, "[!0] 0 & 1"));
        assert!(d.contains("universal edge on line 9"), "{d}");
    }

    #[test]
    fn numbering_errors_name_their_line() {
        assert_eq!(error_line(&with_line(10, "State: 2 {0}")), 10);
        assert_eq!(error_line(&with_line(3, "Start: 5")), 3);
        assert_eq!(error_line(&with_line(11, "[t] 7")), 11);
        match parse(&with_line(2, "States: 3000000000")) {
            Err(Error::BudgetExceeded { what, .. }) => assert!(what.contains("line 2"), "{what}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn table_errors_name_their_lines() {
        assert_eq!(error_line(&with_line(11, "1\n0\n1")), 13);
        let d = nondeterminism(&with_line(9, "[t] 0"));
        assert!(d.contains("letter a (lines 8 and 9)"), "{d}");
    }

    #[test]
    fn sparse_ids_without_states_header_do_not_panic() {
        // Without `States:`, state 5 is declared after state 0 only: ids are the HOA numbers.
        let t = "HOA: v1\nStart: 5\nAP: 0\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[t] 0\n\
                 State: 5 {0}\n[t] 5\n--END--\n";
        let d = parse(t).unwrap();
        assert_eq!(d.initial, 5);
        assert!(d.is_accepting(5) && d.step(5, 0) == 5);
        let far = "HOA: v1\nStart: 0\nAP: 0\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n\
                   [t] 4000000000\n--END--\n";
        assert!(matches!(parse(far), Err(Error::BudgetExceeded { .. })));
    }

    /// A document of one state whose only edge reads `label`.
    fn with_label(label: &str) -> String {
        format!(
            "HOA: v1\nStates: 1\nStart: 0\nAP: 2 \"a\" \"b\"\nAcceptance: 1 Inf(0)\n--BODY--\n\
             State: 0\n[{label}] 0\n--END--\n"
        )
    }

    #[test]
    fn deep_labels_are_errors_not_stack_overflows() {
        // Found by fuzzing (crates/sensynth-core/tests/fuzz_parsers.rs): 200 000 nested `!`
        // or `(` overflowed the stack of the recursive parser, aborting the process.
        for run in ["!", "(", "!(", "(!"] {
            let t = with_label(&format!("{}0", run.repeat(200_000)));
            assert_eq!(error_line(&t), 8, "{run}");
        }
        // A long flat chain adds no depth, and nesting within the bound is fine.
        let chain = vec!["0"; 100_000].join(" & ");
        assert!(parse(&with_label(&format!("{chain} | !0"))).is_ok());
        let nested = format!("{}0{}", "(".repeat(190), ")".repeat(190));
        assert!(parse(&with_label(&format!("{nested} | !0"))).is_ok());
        let msg = parse(&with_label(&format!("{}0", "!".repeat(400))))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("nested more than 200 levels"), "{msg}");
        // At the bound itself, on a thread with the harness's stack, also in debug builds.
        let deepest = format!("{}0{}", "!(".repeat(99), ")".repeat(99));
        let t = with_label(&format!("{deepest} | !0"));
        std::thread::Builder::new()
            .stack_size(2 << 20)
            .spawn(move || assert!(parse(&t).is_ok()))
            .unwrap()
            .join()
            .unwrap();
    }

    #[test]
    fn the_largest_state_number_is_a_size_error() {
        // Found by fuzzing in a debug build: the number of declared states overflowed.
        for start in [0, 5] {
            let t = format!(
                "HOA: v1\nStart: {start}\nAP: 0\nAcceptance: 0 t\n--BODY--\n\
                 State: {}\n[t] 0\n--END--\n",
                u64::MAX
            );
            match parse(&t) {
                Err(Error::BudgetExceeded { what, .. }) => {
                    assert!(what.contains(&format!("state {}", u64::MAX)), "{what}")
                }
                other => panic!("Start: {start}: {other:?}"),
            }
        }
    }

    #[test]
    fn aliases_are_shared_and_their_work_is_bounded() {
        // Each alias doubles the size of the last: copying them took 2^60 nodes of memory.
        let mut t = String::from("HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nAlias: @a0 0\n");
        for i in 1..60 {
            t += &format!("Alias: @a{i} @a{} & @a{}\n", i - 1, i - 1);
        }
        t += "Acceptance: 1 Inf(0)\n--BODY--\nState: 0\n[@a59] 0\n--END--\n";
        match parse(&t) {
            Err(Error::BudgetExceeded { what, .. }) => assert!(what.contains("line 68"), "{what}"),
            other => panic!("{other:?}"),
        }
        // A few doublings are cheap and evaluate as written.
        let small = t.replace("[@a59]", "[@a5]");
        let d = parse(&small).unwrap();
        assert_eq!(d.step(0, 1), 0);
    }

    #[test]
    fn messages_quoting_the_input_stay_one_line() {
        // Found by fuzzing: a string token with a line break was printed as it is.
        let msg = parse(&with_line(2, "States: \"a\nb\""))
            .unwrap_err()
            .to_string();
        assert!(msg.contains(r#"found string "a\nb""#), "{msg}");
        let long = format!("States: \"{}\"", "x".repeat(100));
        let msg = parse(&with_line(2, &long)).unwrap_err().to_string();
        assert!(msg.contains("xxx...\"") && msg.len() < 120, "{msg}");
        // Proposition names are printed in messages (two edges for letter ...) and exports.
        let msg = parse(&with_line(4, "AP: 1 \"a\rb\""))
            .unwrap_err()
            .to_string();
        assert!(
            !msg.contains('\r') && msg.contains("control character"),
            "{msg}"
        );
        assert_eq!(error_line(&with_line(4, "AP: 1 \"a\rb\"")), 4);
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
