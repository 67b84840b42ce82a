"""Documentation generated from the code (`./sarathi docs`)."""
