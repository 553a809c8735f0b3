"""``seatfit --help`` speaks to users, not to the developers of the CLI package."""

from seatfit import cli


def test_top_level_help_is_the_user_description():
    help_text = cli.build_parser().format_help()
    assert "thin layer" not in help_text
    assert " ".join(cli.DESCRIPTION.split()) in " ".join(help_text.split())
    assert "seatfit demo --out out" in " ".join(help_text.split())


def test_the_method_option_offers_the_library_s_methods_and_default():
    import argparse

    from seatfit.cli._fit import add_fit_options
    from seatfit.fitting import METHODS
    from seatfit.fitting._fit import PROTOCOL_METHOD

    parser = argparse.ArgumentParser()
    add_fit_options(parser)
    (action,) = [a for a in parser._actions if a.dest == "method"]
    assert tuple(action.choices) == METHODS
    assert action.default == PROTOCOL_METHOD
