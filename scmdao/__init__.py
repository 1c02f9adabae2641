"""
scmdao: configuration optimization of a supercavitating underwater vehicle with OpenMDAO.

Use the public namespace ``import scmdao.api as sc``; the command line is ``scmdao --help``.
"""

__version__ = '0.1.0'
