"""motorloop.figures"""
