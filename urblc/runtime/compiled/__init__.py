"""The compiled (numba) stepper: the numpy reference path, compiled whole."""
