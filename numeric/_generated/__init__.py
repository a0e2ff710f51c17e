"""Committed generated assembly modules (see symbolic.codegen). DO NOT EDIT.

Importing a module of this package by name (``import pdcouple.numeric._generated.fdm_mixed``) goes
through ``numeric.kernels.VerifiedFinder``: the file's bytes are verified (content hash and
signature) and only those bytes are executed, as ``numeric.kernels.load_verified`` does. The
package path is empty, so the plain file finder never imports a file unverified.
"""
from pdcouple.numeric.kernels import install_finder

__path__ = []
install_finder()
