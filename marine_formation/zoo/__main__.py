"""``python -m marine_formation.zoo``: print the index of the shipped families."""

from . import index

print(index(), end="")
