"""motorloop.io"""
