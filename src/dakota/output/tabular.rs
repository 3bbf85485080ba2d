//! Dakota's tabular data file (annotated, or the deck's `tabular_data` format): written by the
//! built-in solver in Dakota 6.24's layout (module docs of [`super`]) and read from a real Dakota
//! run (annotated format).

use super::c_g;
use crate::dakota::deck::TabularFormat;

/// One row of the tabular file.
#[derive(Debug, Clone, PartialEq)]
pub struct TabularRow {
    /// Variables.
    pub x: Vec<f64>,
    /// Response columns.
    pub responses: Vec<f64>,
}

/// The tabular data file (module docs). `interface_id` is the deck's `id_interface`, if any.
pub fn tabular(
    format: TabularFormat,
    interface_id: Option<&str>,
    var_names: &[String],
    response_names: &[String],
    rows: &[TabularRow],
    prec: usize,
) -> String {
    let mut o = String::new();
    if format.header {
        if format.eval_id {
            o.push_str("%eval_id ");
        } else {
            o.push('%');
        }
        if format.interface_id {
            o.push_str("interface ");
        }
        for n in var_names.iter().chain(response_names) {
            o.push_str(&format!("{n:<14} "));
        }
        o.push('\n');
    }
    for (k, r) in rows.iter().enumerate() {
        if format.eval_id {
            o.push_str(&format!("{:<8} ", k + 1));
        }
        if format.interface_id {
            o.push_str(&format!("{:<10} ", interface_id.unwrap_or("NO_ID")));
        }
        for v in r.x.iter().chain(&r.responses) {
            o.push_str(&format!("{:<14} ", c_g(*v, prec)));
        }
        o.push('\n');
    }
    o
}

/// A parsed tabular file.
#[derive(Debug, Clone, PartialEq)]
pub struct Tabular {
    /// Column names of the variables.
    pub variables: Vec<String>,
    /// Column names of the responses.
    pub responses: Vec<String>,
    /// Per row: eval id, variables, responses.
    pub rows: Vec<(usize, Vec<f64>, Vec<f64>)>,
}

impl Tabular {
    /// ½‖r‖² of row `i`.
    pub fn half_norm_sq(&self, i: usize) -> f64 {
        0.5 * self.rows[i].2.iter().map(|r| r * r).sum::<f64>()
    }
}

/// A line of a tabular file that cannot be read: 1-based line number and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TabularError {
    pub line: usize,
    pub message: String,
}

fn bad(line: usize, message: impl Into<String>) -> TabularError {
    TabularError {
        line,
        message: message.into(),
    }
}

/// Parse Dakota's annotated tabular format; `n_vars` variables follow the id columns.
pub fn read_tabular(text: &str, n_vars: usize) -> Result<Tabular, TabularError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| bad(1, "empty tabular file (no header line)"))?;
    let header = header.trim();
    if !header.starts_with('%') {
        return Err(bad(
            1,
            "no header: expected Dakota's annotated format starting with `%eval_id`",
        ));
    }
    let cols: Vec<&str> = header.trim_start_matches('%').split_whitespace().collect();
    let mut skip = 0;
    if cols.first() == Some(&"eval_id") {
        skip += 1;
    } else {
        return Err(bad(
            1,
            "the first column must be `eval_id` (annotated format)",
        ));
    }
    if cols.get(1) == Some(&"interface") {
        skip += 1;
    }
    if cols.len() < skip + n_vars {
        return Err(bad(
            1,
            format!(
                "{} columns after the id columns, expected at least the deck's {n_vars} variables",
                cols.len() - skip
            ),
        ));
    }
    let variables: Vec<String> = cols[skip..skip + n_vars]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let responses: Vec<String> = cols[skip + n_vars..]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut rows = Vec::new();
    for (i, l) in lines {
        let toks: Vec<&str> = l.split_whitespace().collect();
        if toks.len() != cols.len() {
            return Err(bad(
                i + 1,
                format!("{} columns, the header has {}", toks.len(), cols.len()),
            ));
        }
        let id: usize = toks[0]
            .parse()
            .map_err(|_| bad(i + 1, format!("eval_id `{}` is not an integer", toks[0])))?;
        let mut vals = Vec::with_capacity(toks.len() - skip);
        for t in &toks[skip..] {
            vals.push(
                t.parse::<f64>()
                    .map_err(|_| bad(i + 1, format!("`{t}` is not a number")))?,
            );
        }
        let resp = vals.split_off(n_vars);
        rows.push((id, vals, resp));
    }
    if rows.is_empty() {
        return Err(bad(2, "no evaluations after the header"));
    }
    Ok(Tabular {
        variables,
        responses,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the built-in solver writes, the reader reads back (to the printed precision).
    #[test]
    fn written_tabular_reads_back() {
        let rows = [
            TabularRow {
                x: vec![0.12, 0.2],
                responses: vec![-0.03824081915],
            },
            TabularRow {
                x: vec![0.1125578413, 0.1976609053],
                responses: vec![1.5e-7],
            },
        ];
        let names = ["zeta".to_string(), "xi".to_string()];
        let text = tabular(
            TabularFormat::ANNOTATED,
            None,
            &names,
            &["least_sq_term_1".to_string()],
            &rows,
            10,
        );
        let t = read_tabular(&text, 2).unwrap();
        assert_eq!(t.variables, names);
        assert_eq!(t.responses, ["least_sq_term_1"]);
        assert_eq!(t.rows.len(), 2);
        for (k, (id, x, r)) in t.rows.iter().enumerate() {
            assert_eq!(*id, k + 1);
            assert_eq!(x, &rows[k].x);
            assert_eq!(r, &rows[k].responses);
        }
        let e = read_tabular("%eval_id interface a\n1 NO_ID x\n", 1).unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("`x` is not a number"), "{}", e.message);
    }
}
