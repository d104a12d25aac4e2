"""Scene files a test writes: the packaged ones, changed a little."""


def p1_text(obstacle_position: str | None = None) -> str:
    """P1.toml without its [reference], the obstacle moved if asked."""
    from aros_bench import problems_dir

    text = (problems_dir() / "P1.toml").read_text().split("[reference]")[0]
    if obstacle_position is not None:
        text = text.replace("position = [-430.0, 330.0, 1060.0]", f"position = {obstacle_position}")
    return text
