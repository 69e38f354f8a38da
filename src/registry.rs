//! Extension points by name: a trait whose implementations are listed in one static
//! slice ([`Registry`]), and [`Registered`], the copyable handle by which the command
//! line, scenario files and reports name one of them. Calibration methods
//! ([`crate::calibration::Method`]) and `calibrate`'s output formats
//! ([`crate::report::OutputFormat`]) are registries.

use std::fmt;
use std::hash::{Hash, Hasher};
use std::marker::PhantomData;
use std::str::FromStr;

/// A trait object type whose implementations are listed in one place.
pub trait Registry: Sync + Send + 'static {
    /// What an entry is called in messages ("method", "format").
    const KIND: &'static str;
    /// Every entry, in the order help texts list them.
    fn entries() -> &'static [&'static Self];
    /// The entry's name on the command line and in files.
    fn entry_name(&self) -> &'static str;
    /// One line for `--help`: what the entry does.
    fn entry_summary(&self) -> &'static str;
}

/// A registered entry, by reference: `Copy`, compared and hashed by name, parsed from
/// and printed as its name.
pub struct Registered<T: ?Sized + Registry>(&'static T);

impl<T: ?Sized + Registry> Registered<T> {
    /// Every entry, in registry order.
    pub fn all() -> impl Iterator<Item = Self> {
        T::entries().iter().map(|e| Registered(*e))
    }

    /// The entry called `name`.
    pub fn by_name(name: &str) -> Option<Self> {
        Self::all().find(|e| e.name() == name)
    }

    /// The entry's implementation.
    pub fn get(self) -> &'static T {
        self.0
    }

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        self.0.entry_name()
    }

    /// Every entry's name, comma-separated (for messages).
    pub fn known() -> String {
        Self::all().map(Self::name).collect::<Vec<_>>().join(", ")
    }

    /// A clap value parser that lists the entries in `--help` and rejects other names.
    pub fn value_parser() -> RegisteredParser<T> {
        RegisteredParser(PhantomData)
    }
}

impl<T: ?Sized + Registry> Clone for Registered<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T: ?Sized + Registry> Copy for Registered<T> {}

impl<T: ?Sized + Registry> PartialEq for Registered<T> {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl<T: ?Sized + Registry> Eq for Registered<T> {}

impl<T: ?Sized + Registry> Hash for Registered<T> {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.name().hash(state);
    }
}

impl<T: ?Sized + Registry> fmt::Debug for Registered<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}({})", T::KIND, self.name())
    }
}

impl<T: ?Sized + Registry> fmt::Display for Registered<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl<T: ?Sized + Registry> FromStr for Registered<T> {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::by_name(s)
            .ok_or_else(|| format!("unknown {} `{s}` (known: {})", T::KIND, Self::known()))
    }
}

/// The clap parser of a [`Registered`] value (see [`Registered::value_parser`]).
pub struct RegisteredParser<T: ?Sized + Registry>(PhantomData<fn() -> Registered<T>>);

impl<T: ?Sized + Registry> Clone for RegisteredParser<T> {
    fn clone(&self) -> Self {
        RegisteredParser(PhantomData)
    }
}

impl<T: ?Sized + Registry> clap::builder::TypedValueParser for RegisteredParser<T> {
    type Value = Registered<T>;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<Self::Value, clap::Error> {
        let names = clap::builder::PossibleValuesParser::new(
            Registered::<T>::all().map(|e| e.name()).collect::<Vec<_>>(),
        );
        let name = names.parse_ref(cmd, arg, value)?;
        Ok(Registered::by_name(&name).expect("the parser accepts registered names only"))
    }

    fn possible_values(
        &self,
    ) -> Option<Box<dyn Iterator<Item = clap::builder::PossibleValue> + '_>> {
        Some(Box::new(Registered::<T>::all().map(|e| {
            clap::builder::PossibleValue::new(e.name()).help(e.get().entry_summary())
        })))
    }
}
