"""Case files: the schema, TOML tables, generated docs, starters, case -> model."""
