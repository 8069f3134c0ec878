"""Bundled mavpin vehicles (URDF files and sidecar TOML files).

This folder is installed as the data package ``mavpin_vehicles`` so that
``mavpin.load_vehicle("phantom2")`` finds the files after an editable and after a
regular install. It holds no code.
"""
