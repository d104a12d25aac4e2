"""Robot and scene data files (TOML), installed as package data of aros_bench."""
