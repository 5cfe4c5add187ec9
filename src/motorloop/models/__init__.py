"""motorloop.models"""
