"""The embedded paper data, installed as the package ``beancal_assets`` so code finds it after `pip install .`."""
