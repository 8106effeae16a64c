"""The compiled core's C sources (``dssa_core``, ``dssa_params``, ``dssa_plugin``) and,
once built, its two shared libraries (``setup.py``)."""
