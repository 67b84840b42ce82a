"""The component framework's pure-Python core: errors, plugins, parameters, settings."""
