"""motorloop.preprocess"""
