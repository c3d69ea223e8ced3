"""What a plan leaves on disk: mission files, the path, the report and the pictures, written atomically.
"""
