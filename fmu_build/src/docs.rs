//! `documentation/index.html` of each FMU, generated from its model description.

use fmi_description::{Causality, ModelDescription};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The variable reference of `md` as HTML: one table per causality.
pub fn index_html(md: &ModelDescription, guid: &str) -> String {
    let mut o = String::new();
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">");
    o.push_str(&format!("<title>{}</title>", esc(&md.model_name)));
    o.push_str(
        "<style>body{font-family:sans-serif;max-width:70em;margin:auto}\
         table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;\
         text-align:left;vertical-align:top}code{white-space:nowrap}</style></head><body>\n",
    );
    o.push_str(&format!("<h1>{}</h1>\n", esc(&md.model_name)));
    if let Some(d) = &md.description {
        o.push_str(&format!("<p>{}</p>\n", esc(d)));
    }
    o.push_str(&format!(
        "<p>FMI 2.0 co-simulation, GUID <code>{}</code>. Variable step sizes, FMU state \
         get/set and serialization supported; inputs are held constant over a step.</p>\n",
        esc(guid)
    ));
    if let Some(e) = &md.default_experiment {
        o.push_str(&format!(
            "<p>Default experiment: stop time {} s, step size {} s.</p>\n",
            e.stop_time.unwrap_or(0.0),
            e.step_size.unwrap_or(0.0)
        ));
    }
    for (title, c) in [
        ("Inputs", Causality::Input),
        ("Outputs", Causality::Output),
        ("Parameters", Causality::Parameter),
    ] {
        let vars: Vec<_> = md.variables.iter().filter(|v| v.causality == c).collect();
        if vars.is_empty() {
            continue;
        }
        o.push_str(&format!(
            "<h2>{title}</h2>\n<table><tr><th>name</th><th>type</th><th>unit</th>\
             <th>start</th><th>range</th><th>variability</th><th>description</th></tr>\n"
        ));
        for v in vars {
            let range = match (&v.min, &v.max) {
                (None, None) => String::new(),
                (lo, hi) => format!(
                    "[{}, {}]",
                    lo.as_deref().unwrap_or("-inf"),
                    hi.as_deref().unwrap_or("inf")
                ),
            };
            o.push_str(&format!(
                "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
                 <td>{}</td><td>{}</td></tr>\n",
                esc(&v.name),
                v.ty.as_str(),
                esc(v.unit.as_deref().unwrap_or("")),
                esc(v.start.as_deref().unwrap_or("")),
                esc(&range),
                v.variability.as_str(),
                esc(v.description.as_deref().unwrap_or(""))
            ));
        }
        o.push_str("</table>\n");
    }
    o.push_str("<h2>Log categories</h2>\n<ul>\n");
    for c in &md.log_categories {
        o.push_str(&format!(
            "<li><code>{}</code>: {}</li>\n",
            esc(&c.name),
            esc(&c.description)
        ));
    }
    o.push_str("</ul>\n</body></html>\n");
    o
}
