//! Events of a campaign (`[events]`): named outcomes such as `strike = "danger_clearance_m < 0.1"`,
//! each a boolean column `event_<name>` of every row and a probability in the end summary.
//!
//! An expression compares summary fields (names from `SUMMARY_FIELDS`) with numbers, `status`
//! with a status name (from `RunStatus::ALL`), or a boolean field with `true` / `false` (or
//! alone), joined by `and`, `or`, `not` and parentheses. It is parsed and type-checked when the
//! spec is loaded. Values follow SQL's three-valued logic, so DuckDB evaluates the same text
//! to the same column: a comparison whose field is undefined (null, or a non-finite double) is
//! null; `false and null` is false, `true or null` is true, any other mix with null is null.

use crate::error::InputError;
use crate::outcome::RunStatus;
use crate::summary::{FieldKind, FieldValue, Summary, SUMMARY_FIELDS};

/// Prefix of the event columns.
pub const COLUMN_PREFIX: &str = "event_";

/// One declared event.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub name: String,
    /// `event_<name>`.
    pub column: String,
    /// The expression as written.
    pub text: String,
    expr: Expr,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

impl Op {
    fn holds(self, o: std::cmp::Ordering) -> bool {
        use std::cmp::Ordering::*;
        match self {
            Op::Lt => o == Less,
            Op::Le => o != Greater,
            Op::Gt => o == Greater,
            Op::Ge => o != Less,
            Op::Eq => o == Equal,
            Op::Ne => o != Equal,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Expr {
    /// A double field (index into `SUMMARY_FIELDS`) against a number.
    Num {
        field: usize,
        op: Op,
        value: f64,
    },
    /// A boolean field against true / false (`==` or `!=`).
    Bool {
        field: usize,
        eq: bool,
        value: bool,
    },
    /// A status field against a status name (`==` or `!=`).
    Status {
        field: usize,
        eq: bool,
        value: RunStatus,
    },
    And(Box<Expr>, Box<Expr>),
    Or(Box<Expr>, Box<Expr>),
    Not(Box<Expr>),
}

impl Expr {
    fn fields(&self, out: &mut Vec<usize>) {
        match self {
            Expr::Num { field, .. } | Expr::Bool { field, .. } | Expr::Status { field, .. } => {
                out.push(*field)
            }
            Expr::And(a, b) | Expr::Or(a, b) => {
                a.fields(out);
                b.fields(out);
            }
            Expr::Not(a) => a.fields(out),
        }
    }

    fn eval(&self, values: &[FieldValue<'_>]) -> Option<bool> {
        match self {
            Expr::Num { field, op, value } => match values[*field] {
                FieldValue::F64(Some(x)) if x.is_finite() => {
                    Some(op.holds(x.partial_cmp(value).expect("both finite")))
                }
                _ => None,
            },
            Expr::Bool { field, eq, value } => match values[*field] {
                FieldValue::Bool(Some(b)) => Some((b == *value) == *eq),
                _ => None,
            },
            Expr::Status { field, eq, value } => match values[*field] {
                FieldValue::Status(s) => Some((s == *value) == *eq),
                _ => None,
            },
            Expr::And(a, b) => match (a.eval(values), b.eval(values)) {
                (Some(false), _) | (_, Some(false)) => Some(false),
                (Some(true), Some(true)) => Some(true),
                _ => None,
            },
            Expr::Or(a, b) => match (a.eval(values), b.eval(values)) {
                (Some(true), _) | (_, Some(true)) => Some(true),
                (Some(false), Some(false)) => Some(false),
                _ => None,
            },
            Expr::Not(a) => a.eval(values).map(|b| !b),
        }
    }
}

impl Event {
    /// Parse and check one event (`path` names it in refusals, e.g. `events.strike`).
    pub fn parse(name: &str, text: &str) -> Result<Event, InputError> {
        let path = format!("events.{name}");
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        {
            return Err(InputError::new(
                &path,
                name,
                "an event name is lower-case letters, digits and '_' (it names the column event_<name>)",
            ));
        }
        let tokens = tokenize(text).map_err(|rule| InputError::new(&path, quoted(text), rule))?;
        let mut p = Parser { tokens, pos: 0 };
        let expr = p
            .or()
            .and_then(|e| match p.peek() {
                None => Ok(e),
                Some(t) => Err(format!(
                    "unexpected {} after a complete expression",
                    t.show()
                )),
            })
            .map_err(|rule| InputError::new(&path, quoted(text), rule))?;
        Ok(Event {
            name: name.to_string(),
            column: format!("{COLUMN_PREFIX}{name}"),
            text: text.to_string(),
            expr,
        })
    }

    /// The event's value on one run (None: undefined there).
    pub fn eval(&self, s: &Summary) -> Option<bool> {
        self.expr.eval(&s.values())
    }

    /// The value on a row of borrowed field values in `SUMMARY_FIELDS` order.
    pub fn eval_values(&self, values: &[FieldValue<'_>]) -> Option<bool> {
        self.expr.eval(values)
    }

    /// The summary fields the expression reads (indices into `SUMMARY_FIELDS`, sorted, once).
    pub fn fields(&self) -> Vec<usize> {
        let mut out = Vec::new();
        self.expr.fields(&mut out);
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// All events of a run, in declaration (column) order.
pub fn eval_all(events: &[Event], s: &Summary) -> Vec<Option<bool>> {
    if events.is_empty() {
        return Vec::new();
    }
    let values = s.values();
    events.iter().map(|e| e.eval_values(&values)).collect()
}

fn quoted(text: &str) -> String {
    format!("\"{text}\"")
}

/// Parse `[events]`: each key an event name, each value an expression string. Sorted by name
/// (the column order).
pub fn parse_table(table: Option<&toml::Table>) -> Result<Vec<Event>, InputError> {
    let Some(t) = table else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for (name, v) in t {
        let Some(text) = v.as_str() else {
            return Err(InputError::new(
                format!("events.{name}"),
                v,
                "an event is an expression string, e.g. \"danger_clearance_m < 0.1\"",
            ));
        };
        out.push(Event::parse(name, text)?);
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
}

/// The events of a campaign file's text (`[events]` only; other tables are not checked here).
/// Used where a recorded spec is read back (rerun).
pub fn from_campaign_toml(text: &str, origin: &str) -> Result<Vec<Event>, InputError> {
    let v: toml::Table = toml::from_str(text).map_err(|e| InputError::parse(origin, text, &e))?;
    match v.get("events") {
        None => Ok(Vec::new()),
        Some(toml::Value::Table(t)) => parse_table(Some(t)),
        Some(other) => Err(InputError::new("events", other, "must be a table")),
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Ident(String),
    Num(f64),
    Str(String),
    Op(Op),
    LParen,
    RParen,
}

impl Token {
    fn show(&self) -> String {
        match self {
            Token::Ident(s) => format!("'{s}'"),
            Token::Num(x) => format!("number {x}"),
            Token::Str(s) => format!("string '{s}'"),
            Token::Op(o) => format!("operator {}", op_text(*o)),
            Token::LParen => "'('".into(),
            Token::RParen => "')'".into(),
        }
    }
}

fn op_text(o: Op) -> &'static str {
    match o {
        Op::Lt => "<",
        Op::Le => "<=",
        Op::Gt => ">",
        Op::Ge => ">=",
        Op::Eq => "==",
        Op::Ne => "!=",
    }
}

fn tokenize(text: &str) -> Result<Vec<Token>, String> {
    let c: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch.is_whitespace() {
            i += 1;
        } else if ch == '(' {
            out.push(Token::LParen);
            i += 1;
        } else if ch == ')' {
            out.push(Token::RParen);
            i += 1;
        } else if "<>=!".contains(ch) {
            let two: String = c[i..(i + 2).min(c.len())].iter().collect();
            let (op, n) = match two.as_str() {
                "<=" => (Op::Le, 2),
                ">=" => (Op::Ge, 2),
                "==" => (Op::Eq, 2),
                "!=" => (Op::Ne, 2),
                _ if ch == '<' => (Op::Lt, 1),
                _ if ch == '>' => (Op::Gt, 1),
                _ => {
                    return Err(format!(
                        "unknown operator '{two}': comparisons are <, <=, >, >=, ==, !="
                    ))
                }
            };
            out.push(Token::Op(op));
            i += n;
        } else if ch == '\'' || ch == '"' {
            let end = c[i + 1..]
                .iter()
                .position(|&x| x == ch)
                .ok_or_else(|| format!("unterminated string starting at character {}", i + 1))?;
            out.push(Token::Str(c[i + 1..i + 1 + end].iter().collect()));
            i += end + 2;
        } else if ch.is_ascii_digit() || ch == '-' || ch == '+' || ch == '.' {
            let start = i;
            i += 1;
            while i < c.len()
                && (c[i].is_ascii_alphanumeric()
                    || c[i] == '.'
                    || ((c[i] == '-' || c[i] == '+') && matches!(c[i - 1], 'e' | 'E')))
            {
                i += 1;
            }
            let s: String = c[start..i].iter().collect();
            let x: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
            if !x.is_finite() {
                return Err(format!("'{s}' is not a finite number"));
            }
            out.push(Token::Num(x));
        } else if ch.is_ascii_alphabetic() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_ascii_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            out.push(Token::Ident(c[start..i].iter().collect()));
        } else {
            return Err(format!(
                "unexpected character '{ch}' (expressions use field names, numbers, 'status names', \
                 <, <=, >, >=, ==, !=, and, or, not and parentheses)"
            ));
        }
    }
    Ok(out)
}

struct Parser {
    tokens: Vec<Token>,
    pos: usize,
}

fn is_kw(t: Option<&Token>, kw: &str) -> bool {
    matches!(t, Some(Token::Ident(s)) if s == kw)
}

/// The fields an expression can compare, for refusals.
fn comparable_fields() -> String {
    SUMMARY_FIELDS
        .iter()
        .filter(|f| matches!(f.kind, FieldKind::F64 | FieldKind::Bool | FieldKind::Status))
        .map(|f| f.name)
        .collect::<Vec<_>>()
        .join(", ")
}

fn status_names() -> String {
    RunStatus::ALL
        .iter()
        .map(|s| format!("'{}'", s.as_str()))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Parser {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.pos)
    }
    fn next(&mut self) -> Option<Token> {
        let t = self.tokens.get(self.pos).cloned();
        self.pos += 1;
        t
    }

    fn or(&mut self) -> Result<Expr, String> {
        let mut e = self.and()?;
        while is_kw(self.peek(), "or") {
            self.pos += 1;
            e = Expr::Or(Box::new(e), Box::new(self.and()?));
        }
        Ok(e)
    }

    fn and(&mut self) -> Result<Expr, String> {
        let mut e = self.unary()?;
        while is_kw(self.peek(), "and") {
            self.pos += 1;
            e = Expr::And(Box::new(e), Box::new(self.unary()?));
        }
        Ok(e)
    }

    fn unary(&mut self) -> Result<Expr, String> {
        if is_kw(self.peek(), "not") {
            self.pos += 1;
            return Ok(Expr::Not(Box::new(self.unary()?)));
        }
        match self.next() {
            Some(Token::LParen) => {
                let e = self.or()?;
                match self.next() {
                    Some(Token::RParen) => Ok(e),
                    Some(t) => Err(format!("expected ')', found {}", t.show())),
                    None => Err("missing ')'".into()),
                }
            }
            Some(Token::Ident(name)) => self.comparison(&name),
            Some(t) => Err(format!(
                "expected a field name, 'not' or '(', found {} (a comparison is FIELD OP VALUE)",
                t.show()
            )),
            None => Err("the expression is empty or ends too early".into()),
        }
    }

    fn comparison(&mut self, name: &str) -> Result<Expr, String> {
        let Some(field) = SUMMARY_FIELDS.iter().position(|f| f.name == name) else {
            return Err(format!(
                "unknown summary field '{name}' (fields: {})",
                comparable_fields()
            ));
        };
        let spec = SUMMARY_FIELDS[field];
        let op = match self.peek() {
            Some(Token::Op(o)) => {
                let o = *o;
                self.pos += 1;
                Some(o)
            }
            _ => None,
        };
        match (spec.kind, op) {
            (FieldKind::Bool, None) => Ok(Expr::Bool {
                field,
                eq: true,
                value: true,
            }),
            (_, None) => Err(format!(
                "'{name}' needs a comparison (<, <=, >, >=, ==, !=) and a value"
            )),
            (FieldKind::F64, Some(op)) => match self.next() {
                Some(Token::Num(value)) => Ok(Expr::Num { field, op, value }),
                other => Err(format!(
                    "'{name}' is a number ({}): compare it with a number, not {}",
                    spec.unit,
                    other.map_or("nothing".into(), |t| t.show())
                )),
            },
            (FieldKind::Bool, Some(op)) => {
                let eq = match op {
                    Op::Eq => true,
                    Op::Ne => false,
                    o => {
                        return Err(format!(
                            "'{name}' is a boolean: compare it with == or !=, not {}",
                            op_text(o)
                        ))
                    }
                };
                match self.next() {
                    Some(Token::Ident(v)) if v == "true" || v == "false" => Ok(Expr::Bool {
                        field,
                        eq,
                        value: v == "true",
                    }),
                    other => Err(format!(
                        "'{name}' is a boolean: compare it with true or false, not {}",
                        other.map_or("nothing".into(), |t| t.show())
                    )),
                }
            }
            (FieldKind::Status, Some(op)) => {
                let eq = match op {
                    Op::Eq => true,
                    Op::Ne => false,
                    o => {
                        return Err(format!(
                            "status is a name: compare it with == or !=, not {}",
                            op_text(o)
                        ))
                    }
                };
                match self.next() {
                    Some(Token::Str(v)) => match RunStatus::from_name(&v) {
                        Some(value) => Ok(Expr::Status { field, eq, value }),
                        None => Err(format!(
                            "unknown status '{v}' (statuses: {})",
                            status_names()
                        )),
                    },
                    other => Err(format!(
                        "status is compared with a quoted status name ({}), not {}",
                        status_names(),
                        other.map_or("nothing".into(), |t| t.show())
                    )),
                }
            }
            (_, Some(_)) => Err(format!(
                "'{name}' cannot be compared in an event (fields: {})",
                comparable_fields()
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(status: RunStatus, clearance: Option<f64>, margin: Option<f64>) -> Summary {
        Summary {
            status,
            danger_clearance_m: clearance,
            tension_margin: margin,
            line_sail: margin.map(|m| m > 1.0),
            ..Summary::default()
        }
    }

    #[test]
    fn comparisons_and_connectives() {
        let e = Event::parse("strike", "danger_clearance_m < 0.1").unwrap();
        assert_eq!(e.column, "event_strike");
        assert_eq!(
            e.eval(&summary(RunStatus::Ok, Some(0.05), None)),
            Some(true)
        );
        assert_eq!(
            e.eval(&summary(RunStatus::Ok, Some(0.1), None)),
            Some(false)
        );
        assert_eq!(e.eval(&summary(RunStatus::Ok, None, None)), None);
        assert_eq!(e.eval(&summary(RunStatus::Ok, Some(f64::NAN), None)), None);
        let e = Event::parse("x", "danger_clearance_m<=0.1").unwrap();
        assert_eq!(e.eval(&summary(RunStatus::Ok, Some(0.1), None)), Some(true));
        let e = Event::parse("stuck", "status == 'no_exit'").unwrap();
        assert_eq!(e.eval(&summary(RunStatus::NoExit, None, None)), Some(true));
        assert_eq!(e.eval(&summary(RunStatus::Ok, None, None)), Some(false));
        let e = Event::parse("x", "status != \"ok\"").unwrap();
        assert_eq!(
            e.eval(&summary(RunStatus::Diverged, None, None)),
            Some(true)
        );
        let e = Event::parse("sail", "line_sail").unwrap();
        assert_eq!(e.eval(&summary(RunStatus::Ok, None, Some(2.0))), Some(true));
        let e = Event::parse("nosail", "line_sail == false").unwrap();
        assert_eq!(
            e.eval(&summary(RunStatus::Ok, None, Some(2.0))),
            Some(false)
        );
        // and / or / not with precedence: and binds tighter than or.
        let e = Event::parse(
            "bad",
            "tension_margin < 0 or danger_clearance_m < 0.1 and not status == 'ok'",
        )
        .unwrap();
        assert_eq!(
            e.eval(&summary(RunStatus::Ok, Some(0.0), Some(1.0))),
            Some(false)
        );
        assert_eq!(
            e.eval(&summary(RunStatus::Ok, Some(0.0), Some(-1.0))),
            Some(true)
        );
        let e = Event::parse(
            "bad",
            "(tension_margin < 0 or danger_clearance_m < 0.1) and status == 'ok'",
        )
        .unwrap();
        assert_eq!(
            e.eval(&summary(RunStatus::Ok, Some(0.0), Some(1.0))),
            Some(true)
        );
        let e = Event::parse("e", "tension_margin > -1e-3").unwrap();
        assert_eq!(e.eval(&summary(RunStatus::Ok, None, Some(0.0))), Some(true));
    }

    #[test]
    fn three_valued_logic_is_sql_s() {
        // false and null = false; true or null = true; true and null = null; false or null = null.
        let and = Event::parse("a", "tension_margin < 0 and danger_clearance_m < 0.1").unwrap();
        let or = Event::parse("o", "tension_margin < 0 or danger_clearance_m < 0.1").unwrap();
        assert_eq!(
            and.eval(&summary(RunStatus::Ok, None, Some(1.0))),
            Some(false)
        );
        assert_eq!(and.eval(&summary(RunStatus::Ok, None, Some(-1.0))), None);
        assert_eq!(
            or.eval(&summary(RunStatus::Ok, None, Some(-1.0))),
            Some(true)
        );
        assert_eq!(or.eval(&summary(RunStatus::Ok, None, Some(1.0))), None);
        let not = Event::parse("n", "not tension_margin < 0").unwrap();
        assert_eq!(not.eval(&summary(RunStatus::Ok, None, None)), None);
    }

    #[test]
    fn refusals_name_the_event_the_text_and_the_rule() {
        let cases = [
            (
                "danger_clearence_m < 0.1",
                "unknown summary field 'danger_clearence_m'",
            ),
            ("danger_clearance_m = 0.1", "unknown operator"),
            ("danger_clearance_m =< 0.1", "unknown operator"),
            ("danger_clearance_m < 'ok'", "compare it with a number"),
            ("danger_clearance_m", "needs a comparison"),
            ("status == 'noexit'", "unknown status 'noexit'"),
            ("status < 'ok'", "compare it with == or !="),
            ("status == 3", "quoted status name"),
            ("line_sail < true", "compare it with == or !="),
            ("line_sail == 1", "compare it with true or false"),
            ("danger_point == 'A'", "cannot be compared"),
            ("(tension_margin < 0", "missing ')'"),
            ("tension_margin < 0 or", "ends too early"),
            (
                "tension_margin < 0 tension_margin > 1",
                "after a complete expression",
            ),
            ("tension_margin < 0 & x", "unexpected character '&'"),
            ("tension_margin < 1e400", "not a finite number"),
            ("", "empty"),
        ];
        for (text, rule) in cases {
            let e = Event::parse("strike", text).unwrap_err();
            assert_eq!(e.path, "events.strike", "{text}");
            assert_eq!(e.value, format!("\"{text}\""));
            assert!(e.rule.contains(rule), "{text}: {}", e.rule);
        }
        let e = Event::parse("Strike", "tension_margin < 0").unwrap_err();
        assert!(e.rule.contains("lower-case"), "{e}");
        let t: toml::Table = toml::from_str("x = 3").unwrap();
        let e = parse_table(Some(&t)).unwrap_err();
        assert_eq!(e.path, "events.x");
    }

    #[test]
    fn every_status_name_parses() {
        for s in RunStatus::ALL {
            let e = Event::parse("s", &format!("status == '{}'", s.as_str())).unwrap();
            assert_eq!(e.eval(&summary(*s, None, None)), Some(true));
        }
    }
}
