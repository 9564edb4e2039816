"""The sketch panel's background: a generic face line drawing (placeholder, replaced below)."""
