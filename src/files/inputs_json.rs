//! Controller inputs as JSON (`gpc eval`): an object keyed by `in<k>` or the inputs' names,
//! checked against the grammar, into the flat Table 3 buffer; and output vectors as JSON.

use crate::grammar::{Grammar, InputKind};
use crate::inputs;
use crate::syntax::fmt_num;

/// A vector as JSON; NaN and infinities, which JSON lacks, as the strings "NaN", "inf", "-inf".
pub fn json_vector(v: &[f64]) -> String {
    let parts: Vec<String> = v
        .iter()
        .map(|&x| {
            if x.is_finite() {
                fmt_num(x)
            } else {
                format!("\"{}\"", fmt_num(x))
            }
        })
        .collect();
    format!("[{}]", parts.join(", "))
}

fn json_number(v: &serde_json::Value) -> Option<f64> {
    match v {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::String(s) => match s.as_str() {
            "NaN" => Some(f64::NAN),
            "inf" => Some(f64::INFINITY),
            "-inf" => Some(f64::NEG_INFINITY),
            _ => None,
        },
        _ => None,
    }
}

/// Fills the flat input buffer from a JSON object keyed by `in<k>` or input names. Sensor
/// inputs the tree reads (`needed`, indices of declared inputs) must be present with their exact length (a scan fifth may come
/// from the whole scan `in9`); constants may be omitted and, if given, must equal the grammar's.
pub fn inputs_from_json(
    g: &Grammar,
    v: &serde_json::Value,
    needed: &std::collections::BTreeSet<usize>,
) -> Result<(Vec<f64>, f64), String> {
    let obj = v.as_object().ok_or("the inputs must be a JSON object")?;
    let mut buf = inputs::new_buffer();
    let mut given = vec![false; inputs::INPUT_LEN];
    let mut dt = 0.1;
    for (key, val) in obj {
        if key == "dt" {
            dt = json_number(val)
                .filter(|d| d.is_finite() && *d >= 0.0)
                .ok_or("`dt` must be a non-negative number of seconds")?;
            continue;
        }
        let Some(idx) = g.input(key) else {
            let known: Vec<String> = g
                .inputs
                .iter()
                .map(|i| format!("{}/{}", i.id(), i.name))
                .collect();
            return Err(format!(
                "unknown input `{key}` (the grammar declares {})",
                known.join(", ")
            ));
        };
        let decl = &g.inputs[idx];
        let arr = val
            .as_array()
            .ok_or_else(|| format!("input `{key}` must be an array of numbers"))?;
        let nums: Vec<f64> = arr
            .iter()
            .enumerate()
            .map(|(i, x)| {
                json_number(x).ok_or_else(|| format!("input `{key}`[{i}] is not a number"))
            })
            .collect::<Result<_, _>>()?;
        if nums.len() != decl.len() {
            return Err(format!(
                "input `{key}` ({}) needs {} values, got {}",
                decl.id(),
                decl.len(),
                nums.len()
            ));
        }
        match &decl.kind {
            InputKind::Constant(c) => {
                if c.iter().zip(&nums).any(|(a, b)| a.to_bits() != b.to_bits()) {
                    return Err(format!(
                        "input `{key}` is the constant {c:?} in this grammar"
                    ));
                }
            }
            InputKind::Sensor(_) => {
                let (off, _) =
                    inputs::terminal_slot(decl.k).expect("declared inputs are in1..in14");
                for (j, x) in nums.iter().enumerate() {
                    let at = off + j;
                    if given[at] && buf[at].to_bits() != x.to_bits() {
                        return Err(match at.checked_sub(inputs::SCAN) {
                            Some(beam) => format!(
                                "input `{key}` disagrees with the scan given in in9 at beam {beam}"
                            ),
                            None => format!(
                                "input `{key}` ({}) is given twice with different values",
                                decl.id()
                            ),
                        });
                    }
                    buf[at] = *x;
                    given[at] = true;
                }
            }
        }
    }
    for &i in needed {
        let d = &g.inputs[i];
        if let InputKind::Sensor(_) = d.kind {
            let (off, len) = inputs::terminal_slot(d.k).expect("declared inputs are in1..in14");
            if !given[off..off + len].iter().all(|b| *b) {
                return Err(format!(
                    "missing input `{}` ({}), {} values",
                    d.name,
                    d.id(),
                    d.len()
                ));
            }
        }
    }
    Ok((buf, dt))
}

/// One input object read from `full[start..end]` (a whole `--inputs` file, or one line of a
/// `--steps` file): the filled buffer and `dt`, or an error located in `full`, at the key it
/// is about where there is one.
pub fn read_inputs(
    full: &str,
    (start, end): (usize, usize),
    path: &std::path::Path,
    g: &Grammar,
    needed: &std::collections::BTreeSet<usize>,
) -> Result<(Vec<f64>, f64), crate::syntax::Diagnostic> {
    use crate::syntax::{Diagnostic, Span};
    let text = &full[start..end];
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| Diagnostic::of_json(full, path, start, text, &e))?;
    inputs_from_json(g, &value, needed).map_err(|message| {
        // Messages name their key first: "input `scan` ...", "unknown input `x` ...".
        let key = message.split('`').nth(1);
        let at = key
            .and_then(|k| text.find(&format!("\"{k}\"")))
            .unwrap_or_else(|| text.len() - text.trim_start().len());
        Diagnostic::new(full, path, Span::at(start + at), message)
    })
}
