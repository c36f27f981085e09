"""The examples in the docstrings run and give what they show."""

import doctest

import pytest

import illum
import illum.gl


@pytest.mark.parametrize("module, least", [(illum, 15), (illum.gl, 2)])
def test_docstring_examples(module, least):
    # The examples use the names of their own module (illum's, for the native classes too).
    result = doctest.testmod(module, extraglobs={"np": __import__("numpy")},
                             optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted >= least, result
