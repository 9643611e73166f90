//! Integer codes of the FMUs' enumeration-like variables (`controller`, `trajectory`,
//! `return_policy`, `battery_source`, `thrust_model`, `mode`, `mission_status`): one
//! declaration each, with [`code_table!`], from which the conversions both ways, the names
//! and the table the descriptions are checked against are generated.
//!
//! ```
//! quad_core::code_table! {
//!     /// How the vehicle gets home (`return_policy`).
//!     #[derive(Debug, Clone, Copy, PartialEq, Eq)]
//!     pub enum Policy ("return_policy") {
//!         /// The thrust-loss estimate against eq. (44)'s threshold.
//!         ThrustLoss = 0 => "thrust_loss",
//!         /// The loaded voltage against a fixed threshold.
//!         Voltage = 1 => "voltage",
//!     }
//! }
//! assert_eq!(Policy::from_code(1), Ok(Policy::Voltage));
//! assert_eq!(Policy::Voltage.code(), 1);
//! assert_eq!(Policy::ThrustLoss.name(), "thrust_loss");
//! let e = Policy::from_code(7).unwrap_err().to_string();
//! assert_eq!(e, "return_policy must be one of 0 (thrust_loss), 1 (voltage), got 7");
//! ```
//!
//! Each value's label is the text the model description gives it (`"0 thrust_loss, 1
//! voltage"`); [`check_description`] holds a description to its table.

use std::fmt;

/// One value of a code table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CodeEntry {
    pub code: i32,
    /// The label the model description gives the value.
    pub label: &'static str,
    /// What the value means (the doc comment of the variant).
    pub meaning: &'static str,
}

/// A code that is not in its table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownCode {
    /// The variable's public name.
    pub variable: &'static str,
    pub code: i32,
    pub table: &'static [CodeEntry],
}

impl fmt::Display for UnknownCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        crate::ParamError::from(self.clone()).fmt(f)
    }
}

impl std::error::Error for UnknownCode {}

/// An unknown code is a bad parameter like any other.
impl From<UnknownCode> for crate::ParamError {
    fn from(e: UnknownCode) -> Self {
        let valid: Vec<String> = e
            .table
            .iter()
            .map(|x| format!("{} ({})", x.code, x.label))
            .collect();
        crate::ParamError::new(
            e.variable,
            format!("must be one of {}, got {}", valid.join(", "), e.code),
        )
    }
}

/// Declares an enumeration of integer codes: the enum (with the attributes given, e.g.
/// derives), and `VARIABLE` (the public name), `TABLE` ([`CodeEntry`]s in declaration
/// order, the meaning from each variant's doc comment), `ALL`, `code`, `name` (the label),
/// `meaning` and `from_code` (an [`UnknownCode`] error naming the variable and the valid codes).
#[macro_export]
macro_rules! code_table {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident ($variable:literal) {
            $(
                $(#[doc = $doc:literal])+
                $variant:ident = $code:literal => $label:literal,
            )+
        }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $( $(#[doc = $doc])+ $variant, )+
        }

        // Every table gets every conversion; one a table's users need not call is no defect.
        #[allow(dead_code)]
        impl $name {
            /// The public name of the variable that carries the code.
            pub const VARIABLE: &'static str = $variable;
            /// Every value with its code, label and meaning, in declaration order.
            pub const TABLE: &'static [$crate::codes::CodeEntry] = &[
                $( $crate::codes::CodeEntry {
                    code: $code,
                    label: $label,
                    meaning: concat!($($doc),+).trim_ascii(),
                }, )+
            ];
            /// Every value, in declaration order.
            pub const ALL: [$name; Self::TABLE.len()] = [ $( $name::$variant, )+ ];

            /// The integer code of the value.
            pub fn code(self) -> i32 {
                match self { $( $name::$variant => $code, )+ }
            }

            /// The label the model description gives the value.
            pub fn name(self) -> &'static str {
                match self { $( $name::$variant => $label, )+ }
            }

            /// What the value means.
            pub fn meaning(self) -> &'static str {
                Self::TABLE[self as usize].meaning
            }

            /// The value of `code`, or an error naming the variable and the valid codes.
            pub fn from_code(code: i32) -> Result<Self, $crate::codes::UnknownCode> {
                match code {
                    $( $code => Ok($name::$variant), )+
                    _ => Err($crate::codes::UnknownCode {
                        variable: $variable,
                        code,
                        table: Self::TABLE,
                    }),
                }
            }
        }
    };
}

/// The items of a list separated by `", "` outside parentheses.
fn top_level_items(list: &str) -> Vec<&str> {
    let (mut items, mut depth, mut start) = (Vec::new(), 0i32, 0);
    let bytes = list.as_bytes();
    for (i, &b) in bytes.iter().enumerate() {
        match b {
            b'(' => depth += 1,
            b')' => depth -= 1,
            b',' if depth == 0 && bytes.get(i + 1) == Some(&b' ') => {
                items.push(&list[start..i]);
                start = i + 2;
            }
            _ => {}
        }
    }
    items.push(&list[start..]);
    items
}

/// Checks a variable's description against its code table: after the first `": "`, the
/// description lists, separated by `", "` (outside parentheses), exactly the table's
/// values in its order, each as `<code> <label>` optionally followed by more words
/// (`"0 circle, 1 lawnmower, 2 waypoints (mission_file, a JSON file)"`). The error says
/// what differs.
pub fn check_description(
    variable: &str,
    description: &str,
    table: &[CodeEntry],
) -> Result<(), String> {
    let list = description
        .split_once(": ")
        .map(|(_, l)| l)
        .ok_or_else(|| format!("{variable}: description '{description}' has no ': ' list"))?;
    let items = top_level_items(list);
    if items.len() != table.len() {
        return Err(format!(
            "{variable}: the description lists {} values ('{list}'), the code table {}",
            items.len(),
            table.len()
        ));
    }
    for (item, e) in items.iter().zip(table) {
        let want = format!("{} {}", e.code, e.label);
        let rest = item.strip_prefix(&want);
        if !matches!(rest, Some(r) if r.is_empty() || r.starts_with(' ')) {
            return Err(format!(
                "{variable}: the description has '{item}' where the code table has '{want}'"
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    code_table! {
        /// A test table.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        enum Shape ("shape") {
            /// Round.
            Circle = 0 => "circle",
            /// Back and forth,
            /// in lanes.
            Lawnmower = 1 => "lawnmower",
            /// Before the others.
            Start = -1 => "start",
        }
    }

    #[test]
    fn conversions_both_ways_for_every_value() {
        for s in Shape::ALL {
            assert_eq!(Shape::from_code(s.code()), Ok(s));
        }
        assert_eq!(Shape::Start.code(), -1);
        assert_eq!(Shape::Lawnmower.meaning(), "Back and forth, in lanes.");
        assert_eq!(Shape::TABLE[1].label, "lawnmower");
        let e = Shape::from_code(2).unwrap_err();
        assert_eq!(
            e.to_string(),
            "shape must be one of 0 (circle), 1 (lawnmower), -1 (start), got 2"
        );
    }

    #[test]
    fn an_unknown_code_is_a_parameter_error() {
        let e = crate::ParamError::from(Shape::from_code(5).unwrap_err());
        assert_eq!(e.name, "shape");
        assert_eq!(
            e.message,
            "must be one of 0 (circle), 1 (lawnmower), -1 (start), got 5"
        );
    }

    #[test]
    fn descriptions_are_held_to_the_table() {
        let ok = "Shape: 0 circle, 1 lawnmower (lanes, back and forth), -1 start";
        assert_eq!(check_description("shape", ok, Shape::TABLE), Ok(()));
        for (bad, want) in [
            ("Shape: 0 circle, 1 lawnmower", "lists 2 values"),
            (
                "Shape: 0 circle, 2 lawnmower, -1 start",
                "has '2 lawnmower'",
            ),
            ("Shape: 0 circles, 1 lawnmower, -1 start", "has '0 circles'"),
            ("Shape 0 circle", "no ': ' list"),
        ] {
            let e = check_description("shape", bad, Shape::TABLE).unwrap_err();
            assert!(e.contains(want), "{bad}: {e}");
        }
    }
}
