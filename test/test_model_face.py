"""The model package's docstring is a runnable workflow: it must run as written."""
import doctest

import rail_mem_sim.model


def test_the_model_workflow_in_the_package_docstring_runs():
    result = doctest.testmod(rail_mem_sim.model, optionflags=doctest.ELLIPSIS)
    assert result.attempted >= 8
    assert result.failed == 0
