"""The jinja templates of ``output/templates``: HTML documents (escaped) and Markdown
reports (not escaped; blocks trimmed so that a template reads like its output)."""

from __future__ import annotations

from functools import cache


@cache
def environment(markdown: bool):
    import jinja2

    options = {"autoescape": jinja2.select_autoescape(["html"])}
    if markdown:
        options = {
            "autoescape": False,
            "trim_blocks": True,
            "lstrip_blocks": True,
            "keep_trailing_newline": True,
        }
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("shockopt.output", "templates"),
        undefined=jinja2.StrictUndefined,
        **options,
    )
    env.filters |= {"fmt": fmt, "cell": lambda text: text.replace("|", "\\|")}
    from shockopt.physics.parameters import BY_KEY, display

    env.globals |= {"parameter": BY_KEY.get, "display": display}  # a model value's row
    return env


def render(template: str, /, **context) -> str:
    """The template rendered; a name in ``.md`` is a Markdown report."""
    return environment(template.endswith(".md")).get_template(template).render(**context)


def fmt(value, spec: str, factor: float = 1.0) -> str:
    """``value * factor`` formatted by ``spec``, "-" for None: the templates' ``fmt``
    filter, e.g. ``{{ s.verified.min_gap_m | fmt(".3f", 1e3) }}`` for millimetres."""
    return "-" if value is None else format(value * factor, spec)
