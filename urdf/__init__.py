"""Xacro templates and YAML parameter files of pedexo, installed as the package ``pedexo.urdf_templates``."""
