"""The Hydra config tree of shipstudy, installed as the package ``shipstudy_conf``.

Its YAML files ship as package data, so that ``pkg://shipstudy_conf`` finds them in a checkout
(editable install) and in an installed wheel alike.
"""
