"""The xacro templates of the hcp-bench robot families (data; see the .xacro files)."""
