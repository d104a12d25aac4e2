"""The user reference (model.md, harness.md), shipped as package data; `aros-bench docs` prints it."""
