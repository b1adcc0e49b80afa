"""Scene-file texts shared by the tests of `lola validate` and its fuzz test."""

#: The smallest valid course: 4 m straight ahead on the flat floor, nothing else.
FLAT = """
[start]
pose = [0.0, 0.0, 0.0]
[goal]
pose = [4.0, 0.0, 0.0]
velocity = 0.3
"""
