"""The package's version, in a module of its own: the layers below the API read it (reports,
`view.html`) without importing the top-level package, whose namespace is the public API."""

__version__ = "0.1.0"
