//! OpenSim's functions as the file holds them: a property such as a TransformAxis's `function`
//! or a MovingPathPoint's `x_location` is written as the function's own element carrying the
//! property's name (4.x: `<SimmSpline name="function">`) or inside an element of that name
//! (3.x: `<function><SimmSpline>…</SimmSpline></function>`).

use roxmltree::Node;

use super::xml::{child, elements, Doc};
use crate::error::Result;
use crate::model::file::raw::RawFunction;

/// The function elements musclewrap evaluates.
const FUNCTIONS: [&str; 8] = [
    "Constant",
    "LinearFunction",
    "PolynomialFunction",
    "SimmSpline",
    "NaturalCubicSpline",
    "natCubicSpline",
    "PiecewiseLinearFunction",
    "MultiplierFunction",
];

/// Function elements OpenSim has that musclewrap does not evaluate.
const OTHER_FUNCTIONS: [&str; 6] =
    ["GCVSpline", "StepFunction", "Sine", "PiecewiseConstantFunction", "PiecewiseLinearFunction3", "FunctionSet"];

/// Whether `node` is a function element.
fn is_function(node: &Node) -> bool {
    node.is_element() && {
        let tag = node.tag_name().name();
        FUNCTIONS.contains(&tag) || OTHER_FUNCTIONS.contains(&tag)
    }
}

/// The function element of property `property` of `owner`, if it has one.
pub fn property<'a, 'i>(owner: Node<'a, 'i>, property: &str) -> Option<Node<'a, 'i>> {
    elements(owner)
        .find(|c| is_function(c) && c.attribute("name") == Some(property))
        .or_else(|| child(owner, property).and_then(|p| elements(p).find(is_function)))
}

impl Doc<'_> {
    /// A function element as the TOML's function.
    pub fn function(&self, node: Node) -> Result<RawFunction> {
        let tag = node.tag_name().name();
        let numbers = |key: &str| -> Result<Vec<f64>> {
            self.numbers(node, key)?.ok_or_else(|| self.err(node, format!("missing <{key}>")))
        };
        Ok(match tag {
            "Constant" => RawFunction::Constant { value: self.number(node, "value", 0.0)? },
            "LinearFunction" => {
                let c = numbers("coefficients")?;
                let [slope, intercept] = c[..] else {
                    return Err(self.err(node, format!("{} coefficients: slope and intercept expected", c.len())));
                };
                RawFunction::Linear { slope, intercept }
            }
            "PolynomialFunction" => RawFunction::Polynomial { coefficients: numbers("coefficients")? },
            "SimmSpline" | "NaturalCubicSpline" | "natCubicSpline" => {
                // OpenSim 4 reads a NaturalCubicSpline as a SimmSpline (it renames the type).
                RawFunction::Spline { x: numbers("x")?, y: numbers("y")? }
            }
            "PiecewiseLinearFunction" => RawFunction::PiecewiseLinear { x: numbers("x")?, y: numbers("y")? },
            "MultiplierFunction" => {
                let inner = property(node, "function")
                    .or_else(|| elements(node).find(|c| is_function(c)))
                    .ok_or_else(|| self.err(node, "a MultiplierFunction needs the function it scales"))?;
                RawFunction::Multiplier {
                    scale: self.number(node, "scale", 1.0)?,
                    function: Box::new(self.function(inner)?),
                }
            }
            _ => {
                return Err(self
                    .err(node, format!("the function {tag} is not supported (supported: {})", FUNCTIONS.join(", "))))
            }
        })
    }
}

/// The one function of `owner` however OpenSim writes it (a TransformAxis's).
pub fn function_child<'a, 'i>(owner: Node<'a, 'i>) -> Option<Node<'a, 'i>> {
    elements(owner).find(is_function).or_else(|| child(owner, "function").and_then(|p| elements(p).find(is_function)))
}
